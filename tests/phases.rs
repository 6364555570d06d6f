//! `[[phases]]` (issue 17, items 1 and 5), through the public API and the binary: the run
//! lasts the phases' sum, `trajectory.csv` gains a `phase` column, `summary.json` a `phases`
//! key with PD alone's per-phase error, a frozen phase freezes the weights and a later
//! learning phase learns again, and law (10) on (e, ė) fails both model claims.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use smfel::experiment::{self, RunOptions};
use smfel::report::{ClaimId, Summary};

fn two_link() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/two_link.xml")
}

fn run(sets: &[&str], out: &Path) -> Summary {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let mut opts = RunOptions::for_model(two_link(), None, &sets, out).unwrap();
    opts.plots = false;
    opts.force = true;
    experiment::run(&opts, &AtomicBool::new(false), &mut ())
        .unwrap()
        .summary
}

#[test]
fn law_10_on_e_and_de_learns_no_model_and_both_claims_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let s = run(
        &["phases=[{duration_s=3},{duration_s=2,learn=false}]"],
        dir.path(),
    );
    assert_eq!(s.rows, 5000, "the run lasts the phases' sum");
    let phases = s.phases.as_ref().expect("summary.json has phases");
    assert_eq!(phases.len(), 2);
    assert_eq!((phases[1].start_s, phases[1].end_s), (3.0, 5.0));
    assert!(phases[0].learn && !phases[1].learn);
    let base = phases[1]
        .baseline_rms_e_rad
        .as_ref()
        .expect("PD alone per phase");
    for (j, pd) in base.iter().enumerate() {
        let frozen = phases[1].metrics[j].rms_e_rad.unwrap();
        let learning = phases[0].metrics[j].rms_e_rad.unwrap();
        assert!(pd.unwrap() > 0.0);
        // Frozen, law (10)'s networks on (e, ė) hold no map: the error grows many-fold.
        assert!(frozen > 3.0 * learning, "joint {j}: {frozen} vs {learning}");
    }
    for id in ClaimId::PHASES {
        let rows: Vec<_> = s.claims.iter().filter(|c| c.id == id).collect();
        assert_eq!(rows.len(), 2, "{id}: one row per joint");
        assert!(
            rows.iter().all(|c| c.pass == Some(false)),
            "{id}: {:?}",
            rows
        );
    }
    // The log's last column is the phase index, switching at t = 3 s.
    let text = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().ends_with(",s_p2,phase"));
    let rows: Vec<&str> = lines.collect();
    assert!(rows[2999].starts_with("2.999,") && rows[2999].ends_with(",0"));
    assert!(rows[3000].starts_with("3.0,") && rows[3000].ends_with(",1"));
    // The learning phase's end window is as long as the frozen phase measures (2 s less its
    // 1 s transient): its RMS e recomputed from the log's e columns over t in [2, 3).
    assert_eq!(phases[0].end_window_s, Some(1.0));
    assert_eq!(phases[1].end_window_s, None);
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for j in 0..2 {
        let col = header
            .iter()
            .position(|h| *h == format!("e{}", j + 1))
            .unwrap();
        let e: Vec<f64> = rows[2000..3000]
            .iter()
            .map(|r| r.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let end = phases[0].metrics[j].end_rms_e_rad.unwrap();
        assert!((end - rms).abs() <= 1e-9 * rms, "joint {j}: {end} vs {rms}");
        assert!(phases[1].metrics[j].end_rms_e_rad.is_none());
    }
    // summary.json reads back with its phases and claims.
    let json = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    let back: Summary = serde_json::from_str(&json).unwrap();
    let read = back.phases.as_ref().unwrap();
    assert_eq!(read.len(), 2);
    for (a, b) in read.iter().zip(phases) {
        assert_eq!((a.start_s, a.end_s, a.learn), (b.start_s, b.end_s, b.learn));
        assert_eq!(a.trajectory, b.trajectory);
        let (x, y) = (
            a.metrics[0].rms_e_rad.unwrap(),
            b.metrics[0].rms_e_rad.unwrap(),
        );
        assert!((x - y).abs() <= 1e-15 * y, "{x} vs {y}");
    }
    assert_eq!(back.config.phases.len(), 2);
}

#[test]
fn a_frozen_phase_holds_the_weights_and_a_later_one_learns_again() {
    let dir = tempfile::tempdir().unwrap();
    let weights = |sets: &[&str]| {
        let mut all = vec!["sim.baseline=false", "sim.controller=fel_gradient"];
        all.extend_from_slice(sets);
        run(&all, dir.path()).final_weights.unwrap()
    };
    let frozen_to_end = weights(&["phases=[{duration_s=1},{duration_s=1,learn=false}]"]);
    // nn.freeze_after_s is the same schedule: the same weights, bit for bit.
    let freeze_key = weights(&["sim.duration_s=2", "nn.freeze_after_s=1"]);
    assert_eq!(frozen_to_end, freeze_key);
    // A frozen phase of another reference, then one that learns: the weights move again.
    let relearn = weights(&[
        "phases=[{duration_s=1},{duration_s=0.5,learn=false,trajectory={period_s=1.1}},{duration_s=0.5}]",
    ]);
    let held = weights(&[
        "phases=[{duration_s=1},{duration_s=0.5,learn=false,trajectory={period_s=1.1}},{duration_s=0.5,learn=false}]",
    ]);
    assert_ne!(relearn, held);
    assert_eq!(held, frozen_to_end, "frozen from 1 s in both");
}

#[test]
fn a_disagreeing_duration_is_refused_in_one_line() {
    let out = Command::new(env!("CARGO_BIN_EXE_smfel"))
        .args([
            "run",
            two_link().to_str().unwrap(),
            "--no-plots",
            "--duration",
            "4",
        ])
        .args([
            "--set",
            "phases=[{duration_s=3},{duration_s=2,learn=false}]",
        ])
        .args(["--out", "/nonexistent/never-written"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sim.duration_s"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn a_run_without_phases_has_no_phase_keys() {
    let dir = tempfile::tempdir().unwrap();
    let s = run(&["sim.duration_s=0.5", "sim.baseline=false"], dir.path());
    assert!(s.phases.is_none());
    assert!(s.claims.iter().all(|c| !ClaimId::PHASES.contains(&c.id)));
    let json = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    assert!(!json.contains("\"phases\""));
    let text = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    assert!(text.lines().next().unwrap().ends_with(",s_p2"));
}
