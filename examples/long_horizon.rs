//! The long-horizon study's table and figure from its runs' own files (`scripts/long_horizon.sh`
//! runs them): for each variant `DIR/NAME/seconds.csv` and `DIR/NAME/summary.json`. Prints a
//! markdown table of the four properties ([`smfel::report::long_horizon`]) and draws
//! `DIR/long_horizon.png`.
//!
//! ```sh
//! cargo run --release --example long_horizon -- docs/figures/long_horizon paper e_mod ...
//! ```

use std::path::Path;

use smfel::log::seconds::read_seconds;
use smfel::plot::{self, LongRun};
use smfel::report::long_horizon::joint_properties;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut title =
        "Paper arm, 600 s: per-second max / RMS over every step, each robust variant".to_string();
    if let Some(at) = args.iter().position(|a| a == "--title") {
        if at + 1 < args.len() {
            title = args.remove(at + 1);
        }
        args.remove(at);
    }
    let Some((dir, names)) = args.split_first() else {
        return Err("usage: long_horizon [--title TEXT] DIR NAME...".into());
    };
    let dir = Path::new(dir);
    let mut runs = Vec::new();
    println!(
        "| variant | ‖W1‖ / ‖w2‖ change, half → end, j1; j2; … | max ‖W1‖ 2nd half / 1st half, \
         j1 / j2 / … | max \\|τ\\| / max \\|τ*\\| | RMS e last 10 s (mrad) \
         | max τc share per second | properties met (W, τ, e, τc) per joint |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for name in names {
        let run_dir = dir.join(name);
        let rows = read_seconds(&run_dir.join("seconds.csv"))?;
        let text = std::fs::read_to_string(run_dir.join("summary.json"))?;
        let summary: serde_json::Value = serde_json::from_str(&text)?;
        let duration = summary["config"]["sim"]["duration_s"]
            .as_f64()
            .unwrap_or(0.0);
        let dof = summary["metrics"].as_array().map_or(0, Vec::len);
        let props: Vec<_> = (0..dof)
            .map(|j| {
                let ideal = summary["metrics"][j]["max_abs_tau_ideal_nm"]
                    .as_f64()
                    .unwrap_or(f64::NAN);
                joint_properties(&rows, j + 1, duration, ideal)
            })
            .collect();
        let state = summary["status"]["state"].as_str().unwrap_or("?");
        if props.iter().any(Option::is_none) {
            let t = summary["status"]["t_s"].as_f64().unwrap_or(f64::NAN);
            println!("| {name} | {state} at {t:.1} s | | | | | none |");
        } else {
            let p: Vec<_> = props.into_iter().flatten().collect();
            let join = |f: &dyn Fn(&smfel::report::long_horizon::JointProperties) -> String| {
                p.iter().map(f).collect::<Vec<_>>().join(" / ")
            };
            let changes = p
                .iter()
                .map(|q| {
                    format!(
                        "{:+.1} % / {:+.1} %",
                        100.0 * q.w1_change,
                        100.0 * q.w2_change
                    )
                })
                .collect::<Vec<_>>()
                .join("; ");
            let met: Vec<String> = p
                .iter()
                .map(|q| {
                    q.verdicts()
                        .iter()
                        .map(|v| if *v { "✓" } else { "✗" })
                        .collect::<String>()
                })
                .collect();
            println!(
                "| {name} | {changes} | {} | {} | {} | {} | {} |",
                join(&|q| format!("{:.2}", q.w1_envelope_ratio)),
                join(&|q| format!("{:.2}", q.torque_ratio)),
                join(&|q| format!("{:.3}", 1e3 * q.end_rms_e_rad)),
                join(&|q| format!("{:.1} %", 100.0 * q.max_tau_c_share)),
                met.join(" / "),
            );
        }
        runs.push(LongRun {
            label: name.clone(),
            rows,
        });
    }
    let dof = runs
        .iter()
        .flat_map(|r| r.rows.iter().map(|x| x.joint))
        .max()
        .unwrap_or(1);
    let png = dir.join("long_horizon.png");
    plot::long_horizon(&png, &title, &runs, dof)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
