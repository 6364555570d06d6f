//! Unit tests of [`super`].

use std::path::Path;

use super::*;

/// A short sweep of `nn.alpha` over `alpha` on the paper's arm, into `dir/sweep`.
fn alpha_sweep(dir: &Path, alpha: &[&str]) -> SweepOptions {
    SweepOptions {
        model: PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml")),
        config: None,
        sets: vec!["sim.duration_s=0.2".into(), "sim.baseline=false".into()],
        axes: vec![SweepAxis {
            param: "nn.alpha".into(),
            values: alpha.iter().map(|s| s.to_string()).collect(),
        }],
        out_dir: dir.join("sweep"),
        force: false,
        plant: PlantKind::Mujoco,
        plots: false,
        random: None,
        shard: None,
    }
}

#[test]
fn a_point_that_panics_is_a_failed_row_and_the_others_are_kept() {
    let dir = tempfile::tempdir().unwrap();
    let opts = alpha_sweep(dir.path(), &["100", "200", "300"]);
    let report = sweep_with(
        &opts,
        &AtomicBool::new(false),
        &|_, _| {},
        |run, stop, plan| {
            if run.out_dir.ends_with("nn.alpha=200") {
                panic!("injected failure");
            }
            experiment::run_with(run, stop, &mut (), plan)
        },
    )
    .unwrap();
    let status: Vec<&str> = report.rows.iter().map(|r| r.status.name()).collect();
    assert_eq!(status, ["completed", "failed", "completed"]);
    assert!(report.rows[1].error.contains("injected failure"));
    assert_eq!(report.failures.len(), 1);
    assert!(matches!(report.failures[0].error, PointError::Panic(_)));
    let text = std::fs::read_to_string(&report.csv).unwrap();
    assert_eq!(text.lines().count(), 4, "{text}");
    assert!(text.lines().nth(2).unwrap().contains(",failed,"), "{text}");
}

#[test]
fn a_value_with_a_semicolon_is_one_value_and_a_bad_one_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let opts = alpha_sweep(dir.path(), &["100", "1;2"]);
    let err = sweep(&opts, &AtomicBool::new(false)).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, SweepError::Config { .. }), "{text}");
    assert!(text.contains("1;2") && text.contains("nn.alpha"), "{text}");
    assert!(!opts.out_dir.exists(), "nothing ran: {text}");
}
