//! The five long-run properties (src/report/long_horizon.rs): each reads FAIL on a run that
//! breaks it and only that one, from `seconds.csv` rows and metrics built by hand (a 120 s
//! run), and a run shorter than 60 s has none.

use smfel::log::seconds::SecondRow;
use smfel::log::JointMetrics;
use smfel::report::long_horizon::{long_run_claims, LONG_RUN_MIN_S};
use smfel::report::ClaimId;

const DURATION_S: f64 = 120.0;

/// A run that meets all five: norms swinging with a 1.6 s reference (the second quarter's and
/// the last quarter's envelopes equal), τc share 2 %, RMS e 0.1 mrad.
fn good_rows() -> Vec<SecondRow> {
    (0..120)
        .map(|k| {
            let swing = 1.0 + 0.5 * (k as f64 * 2.0 * std::f64::consts::PI / 1.6).sin();
            SecondRow {
                t_s: k as f64,
                joint: 1,
                steps: 1000,
                max_abs_tau_nm: 10.0,
                rms_e_rad: 1e-4,
                max_abs_e_rad: 2e-4,
                rms_tau_c_nm: 0.1,
                rms_tau_nm: 5.0,
                tau_c_share: if k == 0 { 0.9 } else { 0.02 },
                w1_norm: 10.0 * swing,
                w2_norm: 5.0 * swing,
                w2_bias_nm: 1.0,
                model_smse: f64::NAN,
                model_variance_explained: f64::NAN,
            }
        })
        .collect()
}

fn good_metrics() -> JointMetrics {
    JointMetrics {
        max_abs_tau_after_nm: Some(12.0),
        max_abs_tau_ideal_nm: Some(10.0),
        std_dtau_after_nm: Some(0.5),
        std_dtau_ideal_nm: Some(0.1),
        ..Default::default()
    }
}

fn verdicts(rows: &[SecondRow], m: &JointMetrics) -> Vec<(ClaimId, Option<bool>)> {
    long_run_claims(Ok(rows), std::slice::from_ref(m), DURATION_S)
        .into_iter()
        .map(|c| {
            assert_eq!(ClaimId::of_text(&c.claim), Some(c.id), "{}", c.claim);
            (c.id, c.pass)
        })
        .collect()
}

/// Only `broken` fails.
fn only(broken: Option<ClaimId>, rows: &[SecondRow], m: &JointMetrics) {
    let v = verdicts(rows, m);
    assert_eq!(v.len(), 5);
    for (id, pass) in v {
        assert_eq!(
            pass,
            Some(Some(id) != broken),
            "{id:?} (broken: {broken:?})"
        );
    }
}

#[test]
fn a_bounded_swinging_run_meets_all_five() {
    only(None, &good_rows(), &good_metrics());
}

#[test]
fn each_property_reads_fail_on_a_run_that_breaks_it() {
    let m = good_metrics();
    // (W): ‖W1‖ drifting by 10 % over the last quarter.
    let mut rows = good_rows();
    for r in rows.iter_mut().filter(|r| r.t_s >= 90.0) {
        r.w1_norm *= 1.0 + 0.1 * (r.t_s - 89.0) / 30.0;
    }
    only(Some(ClaimId::LongWeights), &rows, &m);
    // (W) through ‖w2‖ alone.
    let mut rows = good_rows();
    rows[110].w2_norm = 100.0;
    only(Some(ClaimId::LongWeights), &rows, &m);
    // (τ): max |τ| 2.1 × max |τ*|.
    let mut big = m.clone();
    big.max_abs_tau_after_nm = Some(21.0);
    only(Some(ClaimId::LongTorque), &good_rows(), &big);
    // (e): one second of the last 10 s at 7 mrad gives an RMS above 2 mrad.
    let mut rows = good_rows();
    rows[115].rms_e_rad = 7e-3;
    only(Some(ClaimId::LongTracking), &rows, &m);
    // ... while the same second before the last 10 s does not count.
    let mut rows = good_rows();
    rows[100].rms_e_rad = 7e-3;
    only(None, &rows, &m);
    // (τc): a single second at 10 %.
    let mut rows = good_rows();
    rows[60].tau_c_share = 0.1;
    only(Some(ClaimId::LongTauCShare), &rows, &m);
    // (Δτ): std(Δτ) 10.5 × std(Δτ*).
    let mut rough = m.clone();
    rough.std_dtau_after_nm = Some(1.05);
    only(Some(ClaimId::LongChatter), &good_rows(), &rough);
}

#[test]
fn a_run_that_stops_early_fails_and_a_short_run_has_none() {
    let rows = good_rows();
    let v = verdicts(&rows[..100], &good_metrics());
    assert!(v.iter().all(|(_, p)| *p == Some(false)), "{v:?}");
    assert!(long_run_claims(Ok(&rows), &[good_metrics()], LONG_RUN_MIN_S - 1.0).is_empty());
    let na = long_run_claims(
        Err("needs log.seconds = true"),
        &[good_metrics()],
        DURATION_S,
    );
    assert_eq!(na.len(), 5);
    assert!(na
        .iter()
        .all(|c| c.pass.is_none() && c.this_run.contains("log.seconds")));
}
