//! The figures of the transfer study (`scripts/transfer.sh`, issue 17), drawn with the crate's
//! own plot font and plotters (no Python):
//!
//! * `frozen_error.png`: per arm, the frozen RMS e on the held-out references (the mean over
//!   those phases and the arm's joints of RMS e / PD alone's on the same phase) against the
//!   learning time, one curve per controller, log y, the target 0.1 dashed;
//! * `tau_n_vs_tau_star.png` (+ `.csv`): −τn (the network's feedforward, τ = τc − τn) against
//!   τ*, the inverse dynamics of the chain model along the reference, over the first 5 s of a
//!   held-out phase of one run (its `trajectory.csv` and `config.toml`), per joint.
//!
//! `cargo run --release --example transfer_figure -- TABLE.csv MODEL.xml RUN_DIR OUT_DIR [PHASE]`

use std::collections::BTreeMap;
use std::error::Error;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use smfel::config::Config;
use smfel::experiment::analytic_model;
use smfel::log::ideal::IdealTorque;

type Result<T> = std::result::Result<T, Box<dyn Error>>;

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// (arm, controller) -> learning time -> the held-out ratios to PD.
type Curves = BTreeMap<String, BTreeMap<String, BTreeMap<u64, Vec<f64>>>>;

fn read_table(path: &Path) -> Result<Curves> {
    let mut rd = csv::Reader::from_path(path)?;
    let h = rd.headers()?.clone();
    let col = |name: &str| {
        h.iter()
            .position(|c| c == name)
            .ok_or(format!("{}: no column {name}", path.display()))
    };
    let (arm, ctl, learn, phase, ratio) = (
        col("arm")?,
        col("controller")?,
        col("learn_s")?,
        col("phase")?,
        col("ratio_to_pd")?,
    );
    let mut out = Curves::new();
    for row in rd.records() {
        let row = row?;
        // Phases 0 (learning) and 1 (frozen on the training reference) are not held out.
        // A diverged run's phases have no ratio: left out.
        let Ok(r) = row[ratio].parse::<f64>() else {
            continue;
        };
        if row[phase].parse::<u64>()? < 2 {
            continue;
        }
        out.entry(row[arm].to_string())
            .or_default()
            .entry(row[ctl].to_string())
            .or_default()
            .entry(row[learn].parse()?)
            .or_default()
            .push(r);
    }
    Ok(out)
}

fn frozen_error(curves: &Curves, png: &Path) -> Result<()> {
    let n = curves.len().max(1) as u32;
    let root = BitMapBackend::new(png, (520 * n, 460)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, n as usize));
    for ((arm, ctls), area) in curves.iter().zip(areas) {
        let all = ctls.values().flat_map(|c| c.values().flatten());
        let (lo, hi) = all.fold((0.1f64, 0.1f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        let mut chart = ChartBuilder::on(&area)
            .caption(
                format!("{arm}: held-out frozen RMS e / PD"),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(
                (20f64..400f64).log_scale(),
                (lo * 0.7..hi * 1.4).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("learning time (s)")
            .y_desc("mean RMS e / PD alone")
            .draw()?;
        chart
            .draw_series(DashedLineSeries::new(
                [(20.0, 0.1), (400.0, 0.1)],
                6,
                4,
                BLACK.stroke_width(1),
            ))?
            .label("target 0.1")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK));
        for (i, (ctl, by_time)) in ctls.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let pts: Vec<(f64, f64)> = by_time
                .iter()
                .map(|(t, r)| (*t as f64, r.iter().sum::<f64>() / r.len() as f64))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
                .label(ctl.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2)));
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// −τn and τ* per joint over the first 5 s of phase `phase` of the run in `run`.
fn tau_figure(model_path: &Path, run: &Path, phase: usize, out: &Path) -> Result<()> {
    let (config, _) =
        Config::load_for_model(model_path, Some(run.join("config.toml").as_path()), &[])?;
    let model = smfel::mujoco::Model::from_xml(model_path)?;
    let names = smfel::robot::Robot::from_model(&model)?.joint_names();
    let phases = config.bind_phases(model_path, &names)?;
    let p = phases.get(phase).ok_or("no such phase")?;
    let mut ideal = IdealTorque::new(analytic_model(&model)?);
    let csv_path = run.join("trajectory.csv");
    let mut rd = csv::Reader::from_path(&csv_path)?;
    let h = rd.headers()?.clone();
    let t_col = h.iter().position(|c| c == "t").ok_or("no t column")?;
    let n = names.len();
    let tau_cols: Vec<usize> = (1..=n)
        .map(|j| {
            h.iter()
                .position(|c| c == format!("tau_n{j}"))
                .ok_or("no tau_n column")
        })
        .collect::<std::result::Result<_, _>>()?;
    let (t0, t1) = (p.start_s, (p.start_s + 5.0).min(p.end_s));
    let mut rows: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::new();
    for row in rd.records() {
        let row = row?;
        let t: f64 = row[t_col].parse()?;
        if t < t0 || t > t1 {
            continue;
        }
        let ff: Vec<f64> = tau_cols
            .iter()
            .map(|&c| row[c].parse::<f64>().map(|v| -v))
            .collect::<std::result::Result<_, _>>()?;
        rows.push((t, ff, ideal.at(&p.reference, t).to_vec()));
    }
    let mut w = csv::Writer::from_path(out.join("tau_n_vs_tau_star.csv"))?;
    let mut header = vec!["t".to_string()];
    for j in 1..=n {
        header.push(format!("minus_tau_n{j}"));
        header.push(format!("tau_star{j}"));
    }
    w.write_record(&header)?;
    for (t, ff, star) in &rows {
        let mut rec = vec![format!("{t}")];
        for j in 0..n {
            rec.push(format!("{}", ff[j]));
            rec.push(format!("{}", star[j]));
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    let png = out.join("tau_n_vs_tau_star.png");
    let root = BitMapBackend::new(&png, (900, 300 * n as u32 + 40)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!(
            "−τn against τ*, frozen, held-out phase {phase} ({})",
            run.display()
        ),
        ("sans-serif", 18),
    )?;
    for (j, area) in root.split_evenly((n, 1)).into_iter().enumerate() {
        let vals = rows.iter().flat_map(|r| [r.1[j], r.2[j]]);
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let pad = 0.05 * (hi - lo).max(1e-9);
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, lo - pad..hi + pad)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(format!("joint {} (N m)", j + 1))
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                rows.iter().map(|r| (r.0, r.2[j])),
                BLACK.stroke_width(2),
            ))?
            .label("τ* (chain model)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                rows.iter().map(|r| (r.0, r.1[j])),
                COLORS[3].stroke_width(2),
            ))?
            .label("−τn (frozen network)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], COLORS[3].stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        return Err("usage: transfer_figure TABLE.csv MODEL.xml RUN_DIR OUT_DIR [PHASE]".into());
    }
    smfel::plot::ensure_font()?;
    let out = PathBuf::from(&args[3]);
    frozen_error(
        &read_table(Path::new(&args[0]))?,
        &out.join("frozen_error.png"),
    )?;
    let run = Path::new(&args[2]);
    if !run.join("trajectory.csv").is_file() {
        // A study of other controllers only (CONTROLLERS=... scripts/transfer.sh) does not run
        // the figure's run again, and its trajectory is removed after each figure.
        println!(
            "wrote {}/frozen_error.png; tau_n_vs_tau_star.{{png,csv}} left as they were ({} has no \
             trajectory.csv: only a study that runs it writes one)",
            out.display(),
            run.display()
        );
        return Ok(());
    }
    let phase = args.get(4).map_or(Ok(5), |p| p.parse())?;
    tau_figure(Path::new(&args[1]), run, phase, &out)?;
    println!(
        "wrote {}/frozen_error.png, tau_n_vs_tau_star.{{png,csv}}",
        out.display()
    );
    Ok(())
}
