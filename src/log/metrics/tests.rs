//! Unit tests of [`super`].

use super::*;

use crate::control::{ControlInput, ControlOutput, FEL_CHANNELS};

/// Joint 1's (t, e, τc, τ) as one step of a two-joint run; joint 2 is quiet.
type Row = (f64, f64, f64, f64);

fn row(t: f64, e: f64, tau_c: f64, tau: f64) -> Row {
    (t, e, tau_c, tau)
}

fn params() -> MetricsParams {
    MetricsParams {
        transient_s: 1.0,
        elim_fraction: 0.1,
        window_s: 0.1,
        delta: DVector::from_element(2, 0.05),
        kd: DVector::from_element(2, 100.0),
    }
}

/// A run of `steps` steps of 1 ms.
fn sim(steps: u64) -> SimParams {
    SimParams {
        dt_s: 1e-3,
        steps,
        max_abs_dq_rad_s: 100.0,
        lambda: DVector::from_element(2, 10.0),
    }
}

fn metrics_with(
    rows: impl Iterator<Item = Row>,
    steps: u64,
    tau_c: Option<usize>,
) -> Vec<JointMetrics> {
    let mut m = Metrics::new(params(), 2, &sim(steps), tau_c);
    let mut input = ControlInput::new(2, 1e-3);
    let mut out = ControlOutput::new(2, FEL_CHANNELS);
    for (k, (t, e, tc, tau)) in rows.enumerate() {
        input.t_s = t;
        // q = 0: the true error q_des − q is e, as the controller saw it.
        input.q_des[0] = e;
        input.e[0] = e;
        out.channel_mut(0)[0] = tc;
        out.channel_mut(1)[0] = tc - tau;
        out.tau[0] = tau;
        out.tau[1] = 1.0;
        let s_p = DVector::from_row_slice(&[tc / 100.0, 0.0]);
        let step = Step::unperturbed(k as u64, &input, &out, &s_p);
        m.observe(&step).unwrap();
    }
    m.finish()
}

fn metrics_of(rows: impl Iterator<Item = Row>, steps: u64) -> Vec<JointMetrics> {
    metrics_with(rows, steps, Some(0))
}

#[test]
fn elimination_hitting_time_and_rms_by_hand() {
    // 2 s at 1 ms: τc = +20 N m for 0.3 s, then −20 until 0.5 s, then 0.5 N m; τ = 50 N m.
    let rows = (0..2000).map(|k| {
        let t = k as f64 * 1e-3;
        let tau_c = if t < 0.3 {
            20.0
        } else if t < 0.5 {
            -20.0
        } else {
            0.5
        };
        row(t, if t >= 1.0 { 2e-3 } else { 0.1 }, tau_c, 50.0)
    });
    let m = &metrics_of(rows, 2000)[0];
    assert!((m.rms_e_after_rad.unwrap() - 2e-3).abs() < 1e-15);
    assert!((m.tau_c_share_after.unwrap() - 0.01).abs() < 1e-12);
    assert!((m.elimination_threshold_nm - 5.0).abs() < 1e-12);
    assert!((m.tau_c_eliminated_from_s.unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(m.reaching_start_s, Some(0.0));
    assert_eq!(m.s_c_at_reaching_start_nm, Some(20.0));
    assert!((m.hitting_time_s.unwrap() - 0.3).abs() < 1e-12);
    assert!(m.max_abs_s_c_minus_kd_s_p_nm.unwrap() < 1e-12);
    assert_eq!(m.max_abs_tau_c_after_nm, Some(0.5));
}

#[test]
fn a_late_burst_means_not_eliminated() {
    let rows = (0..2000).map(|k| {
        let t = k as f64 * 1e-3;
        row(t, 0.0, if t > 1.95 { 30.0 } else { 0.0 }, 50.0)
    });
    let m = &metrics_of(rows, 2000)[0];
    assert_eq!(m.tau_c_eliminated_from_s, None);
    // One burst in the middle: eliminated from the end of its window.
    let rows = (0..2000).map(|k| {
        let t = k as f64 * 1e-3;
        row(
            t,
            0.0,
            if (1.2..1.25).contains(&t) { 30.0 } else { 0.0 },
            50.0,
        )
    });
    let m = &metrics_of(rows, 2000)[0];
    assert!((m.tau_c_eliminated_from_s.unwrap() - 1.3).abs() < 1e-12);
}

#[test]
fn short_runs_have_no_after_transient_metrics() {
    let rows = (0..100).map(|k| row(k as f64 * 1e-3, 0.0, 1.0, 2.0));
    let m = metrics_of(rows, 100);
    assert_eq!(m[0].rms_e_after_rad, None);
    assert_eq!(m[0].tau_c_share_after, None);
}

#[test]
fn torque_bound_and_smoothness_by_hand() {
    // 2 s at 1 ms, transient 1 s: τ = 50 + 3 (−1)^k. After the transient (k = 1000..=2000,
    // 1001 steps) Δτ alternates −6, +6, ..., 1000 increments of mean 0: std(Δτ) = 6 N m,
    // and max |τ| = 53 N m. Before the transient τ = 500 N m, which neither figure sees.
    let rows = (0..2001).map(|k| {
        let t = k as f64 * 1e-3;
        let alt = if k % 2 == 0 { 3.0 } else { -3.0 };
        row(t, 0.0, 0.0, if t >= 1.0 { 50.0 + alt } else { 500.0 })
    });
    let m = &metrics_of(rows, 2001)[0];
    assert_eq!(m.max_abs_tau_after_nm, Some(53.0));
    assert!((m.std_dtau_after_nm.unwrap() - 6.0).abs() < 1e-12, "{m:?}");
    // Without an analytic model there is no τ*.
    assert_eq!(m.max_abs_tau_ideal_nm, None);
    assert_eq!(m.std_dtau_ideal_nm, None);
    // An uneven ramp: τ = 0, 1, 3, 6 after the transient, Δτ = 1, 2, 3: mean 2, population
    // variance ((−1)² + 0² + 1²) / 3 = 2/3.
    let rows = [0.0, 1.0, 3.0, 6.0]
        .into_iter()
        .enumerate()
        .map(|(k, tau)| row(1.0 + k as f64 * 1e-3, 0.0, 0.0, tau));
    let m = &metrics_of(rows, 4)[0];
    assert!((m.std_dtau_after_nm.unwrap() - (2.0f64 / 3.0).sqrt()).abs() < 1e-15);
    assert_eq!(m.max_abs_tau_after_nm, Some(6.0));
    // One step after the transient has no increment.
    let m = &metrics_of(std::iter::once(row(1.0, 0.0, 0.0, 2.0)), 1)[0];
    assert_eq!(m.std_dtau_after_nm, None);
    assert_eq!(m.max_abs_tau_after_nm, Some(2.0));
}

#[test]
fn the_end_window_is_the_last_tenth_and_at_least_one_window() {
    // 2000 planned steps: the last 10 % is 200 steps (≥ one 100-step window), from 1.8 s.
    let rows = (0..2000).map(|k| {
        let t = k as f64 * 1e-3;
        row(t, if k >= 1800 { 2e-3 } else { 0.05 }, 0.0, 1.0)
    });
    let m = &metrics_of(rows, 2000)[0];
    assert!((m.end_window_from_s.unwrap() - 1.8).abs() < 1e-12);
    assert!((m.rms_e_end_rad.unwrap() - 2e-3).abs() < 1e-15);
    // 500 steps: 10 % is 50 steps, less than a window, so the window is 100 steps.
    let rows = (0..500).map(|k| row(k as f64 * 1e-3, if k >= 400 { 1e-3 } else { 1.0 }, 0.0, 1.0));
    let m = &metrics_of(rows, 500)[0];
    assert!((m.end_window_from_s.unwrap() - 0.4).abs() < 1e-12);
    assert!((m.rms_e_end_rad.unwrap() - 1e-3).abs() < 1e-15);
    // 50 steps, shorter than a window: the whole run.
    let m = &metrics_of((0..50).map(|k| row(k as f64 * 1e-3, 0.5, 0.0, 1.0)), 50)[0];
    assert_eq!(m.end_window_from_s, Some(0.0));
    assert!((m.rms_e_end_rad.unwrap() - 0.5).abs() < 1e-15);
    // A run that stops before its end window has no end figure.
    let m = &metrics_of((0..1000).map(|k| row(k as f64 * 1e-3, 0.5, 0.0, 1.0)), 2000)[0];
    assert_eq!(m.rms_e_end_rad, None);
}

#[test]
fn weight_growth_by_hand() {
    let mut m = JointMetrics::default();
    m.set_weight_norms((10.0, 2.0), (10.4, 1.0));
    assert!((m.w1_norm_growth_last_quarter.unwrap() - 0.04).abs() < 1e-15);
    assert_eq!(m.w2_norm_growth_last_quarter, Some(-0.5));
    assert_eq!(
        (m.w1_norm_at_75pct, m.w2_norm_at_end),
        (Some(10.0), Some(1.0))
    );
}

#[test]
fn ideal_torque_of_the_reference_is_the_two_link_closed_form() {
    use crate::dynamics::ArmParams;
    use crate::mujoco::Model;
    use nalgebra::Vector2;

    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
    let model = Model::from_xml(path).unwrap();
    let arm = ArmParams::from_model(&model).unwrap();
    let chain = Chain::from_model(&model).unwrap();
    // Hand states of the reference (q_des, q̇_des, q̈_des), both after the transient.
    let states = [
        ([0.3, -0.7], [1.1, -0.4], [2.0, 3.0]),
        ([-1.2, 2.1], [-0.5, 0.9], [-4.0, 1.5]),
        ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
    ];
    let ideal: Vec<Vector2<f64>> = states
        .iter()
        .map(|(q, dq, ddq)| {
            arm.inverse(
                &Vector2::from(*q),
                &Vector2::from(*dq),
                &Vector2::from(*ddq),
            )
        })
        .collect();
    let mut m = Metrics::new(params(), 2, &sim(3), Some(0)).with_ideal_torque(chain);
    let mut input = ControlInput::new(2, 1e-3);
    let out = ControlOutput::new(2, FEL_CHANNELS);
    let s_p = DVector::zeros(2);
    for (k, (q, dq, ddq)) in states.iter().enumerate() {
        input.t_s = 1.0 + k as f64 * 1e-3;
        input.q_des.copy_from_slice(q);
        input.dq_des.copy_from_slice(dq);
        input.ddq_des.copy_from_slice(ddq);
        let step = Step::unperturbed(k as u64, &input, &out, &s_p);
        m.observe(&step).unwrap();
    }
    let m = m.finish();
    for j in 0..2 {
        // max |τ*| and the spread of its two increments, from the closed form.
        let max = ideal.iter().map(|t| t[j].abs()).fold(0.0, f64::max);
        let (d1, d2) = (ideal[1][j] - ideal[0][j], ideal[2][j] - ideal[1][j]);
        let std = (d1 - d2).abs() / 2.0;
        let got_max = m[j].max_abs_tau_ideal_nm.unwrap();
        let got_std = m[j].std_dtau_ideal_nm.unwrap();
        assert!(
            (got_max - max).abs() < 1e-10 * max,
            "joint {j}: {got_max} vs {max}"
        );
        assert!(
            (got_std - std).abs() < 1e-10 * std,
            "joint {j}: {got_std} vs {std}"
        );
    }
    // At rest τ* is the gravity torque, which the shoulder feels.
    assert!(ideal[2][0].abs() > 1.0, "{ideal:?}");
}

#[test]
fn without_a_tau_c_channel_the_tau_c_metrics_do_not_exist() {
    let rows = (0..2000).map(|k| row(k as f64 * 1e-3, 1e-3, 5.0, 50.0));
    let m = &metrics_with(rows, 2000, None)[0];
    assert!((m.rms_e_after_rad.unwrap() - 1e-3).abs() < 1e-15);
    assert_eq!(m.tau_c_share_after, None);
    assert_eq!(m.tau_c_eliminated_from_s, None);
    assert_eq!(m.hitting_time_s, None);
    assert_eq!(m.max_abs_s_c_minus_kd_s_p_nm, None);
}
