//! Cross-check of the analytic dynamics against the engine (`smfel check`), for any model
//! [`Chain::from_model`] accepts. Joint limits and contacts ([`Robot::constraints`], with
//! MuJoCo's collision filter applied) act only where they are hit, through the engine's
//! constraint solver: a model that has any is compared with both switched off in a copy of
//! the engine's model, and the report's notes name them.
//!
//! At seeded random states (per joint q ∈ (−π, π), q̇ ∈ (−10, 10) rad/s, q̈ ∈ (−50, 50) rad/s²,
//! τ ∈ (−200, 200) N m, clamped to a motor's range when it has one): M(q) against `mj_fullM`,
//! C(q, q̇) q̇ + G(q) against `qfrc_bias`, −D q̇ against `qfrc_passive`, gear · ctrl against
//! `qfrc_actuator`, inverse dynamics against `mj_inverse`'s `qfrc_inverse`, forward acceleration
//! against `mj_forward`'s `qacc` with ctrl = τ / gear. Then an open-loop torque profile drives
//! both the engine and the [`Chain`] integrated by [`Rk4`] for a few seconds, compared by the
//! largest joint-angle difference.
//!
//! The trajectory row can only match when the model's integrator is RK4: for any other
//! integrator the row is still computed and shown, but marked skipped (neither pass nor
//! fail), and a note in the report says why.

use std::borrow::Borrow;
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dynamics::{Chain, Dynamics, Rk4};
use crate::mujoco::{Data, DisableFlag, MjError, Model};
use crate::report::text::{lpad, pad};
use crate::robot::{Constraint, ModelError, Robot};

/// Settings of a cross-check.
#[derive(Debug, Clone, Copy)]
pub struct CheckParams {
    /// Number of random states.
    pub states: usize,
    /// Seed of the random states.
    pub seed: u64,
    /// Length of the open-loop trajectory comparison (s).
    pub trajectory_s: f64,
    /// Relative tolerance for M, bias, inverse and forward dynamics.
    pub rel_tol: f64,
    /// Absolute tolerance on the joint angles of the trajectory comparison (rad).
    pub traj_tol_rad: f64,
}

impl Default for CheckParams {
    fn default() -> Self {
        CheckParams {
            states: 500,
            seed: 2022,
            trajectory_s: 2.0,
            rel_tol: 1e-9,
            traj_tol_rad: 1e-9,
        }
    }
}

/// One row of the check's table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckRow {
    /// What was compared.
    pub quantity: &'static str,
    /// Unit of the absolute error.
    pub unit: &'static str,
    /// Worst absolute error max |analytic − engine| over all samples.
    pub worst_abs: f64,
    /// Worst relative error max |Δ| / max |engine| per sample, where the tolerance is relative.
    pub worst_rel: Option<f64>,
    /// Tolerance, on `worst_rel` when it exists, else on `worst_abs`.
    pub tolerance: f64,
    /// The comparison is shown but not judged (see the report's notes): pass = n/a.
    pub skipped: bool,
}

/// The outcome of one row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Verdict {
    /// Within tolerance.
    Pass,
    /// Beyond tolerance, or NaN.
    Fail,
    /// Not judged (n/a); the report's notes say why.
    Skipped,
}

impl CheckRow {
    /// The error the tolerance applies to.
    pub fn judged(&self) -> f64 {
        self.worst_rel.unwrap_or(self.worst_abs)
    }

    /// Pass, fail (NaN fails) or skipped.
    pub fn verdict(&self) -> Verdict {
        if self.skipped {
            Verdict::Skipped
        } else if self.judged() <= self.tolerance {
            Verdict::Pass
        } else {
            Verdict::Fail
        }
    }

    /// Whether the row does not fail: within tolerance, or skipped (check [`CheckRow::verdict`]
    /// to tell the two apart).
    pub fn pass(&self) -> bool {
        self.verdict() != Verdict::Fail
    }
}

/// Outcome of a cross-check.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckReport {
    /// The model's file, as it was given ([`Model::path`]).
    pub model: PathBuf,
    /// Length of the open-loop trajectory compared (s), [`CheckParams::trajectory_s`].
    pub trajectory_s: f64,
    /// Number of joints.
    pub dof: usize,
    /// Joint names, root to tip.
    pub joint_names: Vec<String>,
    /// Names of the moving bodies, parent before child.
    pub body_names: Vec<String>,
    /// Masses of the moving bodies (kg), as the analytic side read them.
    pub body_masses: Vec<f64>,
    /// Motor gears, one per joint.
    pub gears: Vec<f64>,
    /// Gravity (m/s²) as it acts (zero when disabled).
    pub gravity: [f64; 3],
    /// The model's integrator ("RK4", "Euler", "implicit").
    pub integrator: String,
    /// Physics timestep (s).
    pub timestep_s: f64,
    /// Number of random states compared.
    pub states: usize,
    /// Seed of the random states.
    pub seed: u64,
    /// What the reader must know to interpret the rows (skipped rows, clamped torques).
    pub notes: Vec<String>,
    /// One row per compared quantity.
    pub rows: Vec<CheckRow>,
}

impl CheckReport {
    /// Whether no row failed (skipped rows do not fail; see [`CheckReport::notes`]).
    pub fn pass(&self) -> bool {
        self.rows.iter().all(CheckRow::pass)
    }
}

/// The table `smfel check` prints: what was compared and read from the model, one line per
/// row with its worst difference, tolerance and verdict, then the notes.
impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "analytic chain model (Newton–Euler, CRBA) vs MuJoCo {} on {} ({} joints; {} random \
             states, seed {}; {} s trajectory, {} integrator)",
            crate::mujoco::version_text(crate::mujoco::version()),
            self.model.display(),
            self.dof,
            self.states,
            self.seed,
            self.trajectory_s,
            self.integrator
        )?;
        let masses: Vec<String> = self
            .body_names
            .iter()
            .zip(&self.body_masses)
            .map(|(b, m)| format!("{b} {m} kg"))
            .collect();
        writeln!(
            f,
            "read from the model: joints {}; bodies {}; gears {:?}; gravity {:?} m/s²\n",
            self.joint_names.join(", "),
            masses.join(", "),
            self.gears,
            self.gravity
        )?;
        writeln!(
            f,
            "{}  {:>20}  {:>10}  {:>9}  verdict",
            pad("quantity", 36),
            "worst |Δ|",
            "worst rel",
            "tolerance"
        )?;
        for row in &self.rows {
            let abs = format!("{:.3e} {}", row.worst_abs, row.unit);
            let rel = row
                .worst_rel
                .map_or("-".to_string(), |r| format!("{r:.3e}"));
            let tol = match row.worst_rel {
                Some(_) => format!("{:.0e} rel", row.tolerance),
                None => format!("{:.0e} {}", row.tolerance, row.unit),
            };
            let verdict = match row.verdict() {
                Verdict::Pass => "pass",
                Verdict::Fail => "FAIL",
                Verdict::Skipped => "skipped",
            };
            writeln!(
                f,
                "{}  {}  {:>10}  {:>9}  {verdict}",
                pad(row.quantity, 36),
                lpad(&abs, 20),
                rel,
                tol,
            )?;
        }
        for note in &self.notes {
            writeln!(f, "note: {note}")?;
        }
        Ok(())
    }
}

/// The larger of two errors, where NaN counts as the largest (`f64::max` would drop it).
fn worse(acc: f64, x: f64) -> f64 {
    if acc.is_nan() || x.is_nan() {
        f64::NAN
    } else {
        acc.max(x)
    }
}

/// Running worst absolute and relative error of one compared quantity.
#[derive(Debug, Clone, Copy, Default)]
struct Worst {
    abs: f64,
    rel: f64,
}

impl Worst {
    fn add(&mut self, analytic: &[f64], engine: &[f64]) {
        let diff = analytic
            .iter()
            .zip(engine)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, worse);
        let scale = engine.iter().map(|y| y.abs()).fold(0.0, worse).max(1e-300);
        self.abs = worse(self.abs, diff);
        self.rel = worse(self.rel, diff / scale);
    }
}

/// The open-loop torque profile of the two-link arm used for the trajectory comparison: two
/// incommensurate sinusoids, so the arm swings through a large part of its workspace and the
/// Coriolis terms matter.
pub fn open_loop_torque(t_s: f64) -> [f64; 2] {
    use std::f64::consts::PI;
    [
        40.0 * (2.0 * PI * t_s / 1.6).sin(),
        15.0 * (2.0 * PI * t_s / 0.7).cos() - 15.0,
    ]
}

/// Periods (s) of the per-joint sinusoids of [`OpenLoop`], cycled (and stretched by 10 % per
/// cycle) for longer chains.
const PERIODS_S: [f64; 6] = [1.6, 0.7, 1.3, 0.9, 1.1, 0.8];

/// Swing of [`OpenLoop`] a free joint of inertia M_jj would make (rad).
const SWING_RAD: f64 = 0.1;

fn period_s(j: usize) -> f64 {
    PERIODS_S[j % PERIODS_S.len()] * (1.0 + 0.1 * (j / PERIODS_S.len()) as f64)
}

/// The open-loop torque profile of the trajectory comparison and its start pose.
///
/// For two joints: today's profile [`open_loop_torque`] from q = (−π/2, 0). For any other
/// chain: from the rest pose q_r the arm hangs in (found by letting the analytic chain settle
/// from qpos0 under gravity with artificial damping; qpos0 without gravity),
/// τ_j(t) = A_j sin(2π t / T_j + j) with incommensurate periods T_j and
/// A_j = 0.1 rad · M_jj(q_r) (2π / T_j)², the torque that would swing a free joint of inertia
/// M_jj by 0.1 rad: the arm swings by up to a couple of radians around a stable pose (roll
/// joints with little restoring gravity and no damping may spin further).
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoop {
    /// Start pose (rad), one per joint.
    pub q0: Vec<f64>,
    /// Amplitudes A_j (N m); empty for the two-link profile.
    pub amplitude_nm: Vec<f64>,
}

impl OpenLoop {
    /// The profile for `robot` (see the type docs).
    pub fn new(robot: &Robot, chain: &mut Chain) -> OpenLoop {
        use std::f64::consts::PI;
        let n = robot.dof();
        if n == 2 {
            return OpenLoop {
                q0: vec![-PI / 2.0, 0.0],
                amplitude_nm: Vec::new(),
            };
        }
        let q0: Vec<f64> = robot.joints.iter().map(|j| j.qpos0).collect();
        let mut m = DMatrix::zeros(n, n);
        chain.mass_matrix(&q0, &mut m);
        let q0 = settle(chain, q0, &m);
        chain.mass_matrix(&q0, &mut m);
        let amplitude_nm = (0..n)
            .map(|j| {
                let w = 2.0 * PI / period_s(j);
                SWING_RAD * m[(j, j)] * w * w
            })
            .collect();
        OpenLoop { q0, amplitude_nm }
    }

    /// Joint torques at time `t_s` into `tau`.
    pub fn torque(&self, t_s: f64, tau: &mut [f64]) {
        use std::f64::consts::PI;
        if self.amplitude_nm.is_empty() {
            tau.copy_from_slice(&open_loop_torque(t_s));
            return;
        }
        for (j, (t, a)) in tau.iter_mut().zip(&self.amplitude_nm).enumerate() {
            let period =
                PERIODS_S[j % PERIODS_S.len()] * (1.0 + 0.1 * (j / PERIODS_S.len()) as f64);
            *t = a * (2.0 * PI * t_s / period + j as f64).sin();
        }
    }
}

/// The rest pose the chain hangs in: from `q0`, RK4 at 1 ms with artificial damping torques
/// −10 s⁻¹ · M_jj(q0) q̇_j for up to 30 s, until q̇ and q̈ vanish. Starting there, the open-loop
/// swing stays near a stable equilibrium instead of whipping the arm round from wherever
/// qpos0 put it (which makes an undamped arm chaotic enough to amplify rounding differences
/// between the two sides past the trajectory tolerance).
fn settle(chain: &mut Chain, q0: Vec<f64>, m0: &DMatrix<f64>) -> Vec<f64> {
    let n = q0.len();
    if chain.robot().gravity.norm() == 0.0 {
        return q0;
    }
    let (mut q, mut dq, mut tau, mut ddq) = (q0.clone(), vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut rk4 = Rk4::new(n);
    for _ in 0..30_000 {
        for j in 0..n {
            tau[j] = -10.0 * m0[(j, j)] * dq[j];
        }
        rk4.step(chain, &mut q, &mut dq, &tau, 1e-3);
        chain.forward(&q, &dq, &tau, &mut ddq);
        if q.iter().chain(&dq).any(|x| !x.is_finite()) {
            return q0;
        }
        if dq.iter().chain(&ddq).all(|x| x.abs() < 1e-9) {
            break;
        }
    }
    q
}

/// The joint-torque interval a motor can deliver: gear · ctrlrange (sorted), or everything.
fn torque_range(robot: &Robot, j: usize) -> (f64, f64) {
    let a = &robot.actuators[j];
    match a.ctrl_range {
        Some((lo, hi)) => {
            let (x, y) = (a.gear * lo, a.gear * hi);
            (x.min(y), x.max(y))
        }
        None => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

/// Writes joint torques `tau` as controls ctrl = τ / gear.
fn set_ctrl(robot: &Robot, data: &mut Data, tau: &[f64]) {
    let ctrl = data.ctrl_mut();
    for (a, t) in robot.actuators.iter().zip(tau) {
        ctrl[a.id] = t / a.gear;
    }
}

/// Runs every comparison of the [`Chain`] read from `model` (an `Arc<Model>` or a
/// `&Arc<Model>`) against the engine on the same model. Fails when the model is not one the
/// chain mirrors ([`Chain::from_model`]), when
/// `params.states` is 0 or a duration or tolerance is not positive, or when the engine raises
/// a warning.
///
/// ```
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
/// let model = std::sync::Arc::new(smfel::mujoco::Model::from_xml(path)?);
/// let params = smfel::check::CheckParams { states: 20, ..Default::default() };
/// let report = smfel::check::cross_check(&model, &params)?;
/// assert!(report.pass(), "{report:#?}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn cross_check(
    model: impl Borrow<Arc<Model>>,
    params: &CheckParams,
) -> Result<CheckReport, CheckError> {
    let model = model.borrow();
    let chain = Chain::from_model(model)?;
    let constraints = chain.robot().constraints(model);
    if constraints.is_empty() {
        return cross_check_chain(model, chain, params);
    }
    // Friction loss, limits and contacts are the engine's constraint solver's, which the
    // chain leaves out (limits and contacts act only where they are hit): the smooth dynamics
    // are compared with the three switched off.
    let mut smooth = model.duplicate()?;
    smooth.set_disabled(DisableFlag::Frictionloss, true);
    smooth.set_disabled(DisableFlag::Limit, true);
    smooth.set_disabled(DisableFlag::Contact, true);
    let mut report = cross_check_chain(&Arc::new(smooth), chain, params)?;
    let names: Vec<String> = constraints.iter().map(|c| c.short()).collect();
    let friction = constraints
        .iter()
        .any(|c| matches!(c, Constraint::Frictionloss { .. }));
    report.notes.push(format!(
        "{} are the engine's constraint solver's, left out of the chain model: off in the \
         engine for this check, so the rows compare the dynamics away from them ({})",
        match friction {
            true => "friction loss, limits and contacts",
            false => "limits and contacts",
        },
        names.join(", ")
    ));
    Ok(report)
}

/// The most random states a check compares.
pub const MAX_STATES: usize = 1_000_000;

/// As [`cross_check`], with the analytic side given: how a wrong model is shown to fail (e.g.
/// a [`Chain::scale_link`] of 1 %). `chain` must describe the joints of `model`.
pub fn cross_check_chain(
    model: &Arc<Model>,
    mut chain: Chain,
    params: &CheckParams,
) -> Result<CheckReport, CheckError> {
    if params.states == 0 {
        return Err(CheckError::Params(
            "states = 0 compares nothing; ask for at least one random state".into(),
        ));
    }
    if params.states > MAX_STATES {
        return Err(CheckError::Params(format!(
            "states = {} is more than {MAX_STATES} random states (hours of work that tell \
             nothing more)",
            params.states
        )));
    }
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(positive(params.trajectory_s) && positive(params.rel_tol) && positive(params.traj_tol_rad))
    {
        return Err(CheckError::Params(format!(
            "trajectory_s = {}, rel_tol = {}, traj_tol_rad = {} must be finite and positive",
            params.trajectory_s, params.rel_tol, params.traj_tol_rad
        )));
    }
    let robot = chain.robot().clone();
    let n = robot.dof();
    if n != model.nv() {
        return Err(CheckError::Params(format!(
            "the analytic model has {n} joints, the engine's model {}",
            model.nv()
        )));
    }
    let mut notes = Vec::new();
    let mut data = Data::new(Arc::clone(model))?;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut worst = [Worst::default(); 6];
    let (mut m, mut full_m) = (DMatrix::zeros(n, n), vec![0.0; n * n]);
    let (mut q, mut dq, mut ddq, mut tau, mut out) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let pi = std::f64::consts::PI;
    let mut clamped = 0usize;
    for _ in 0..params.states {
        q.iter_mut().for_each(|x| *x = rng.gen_range(-pi..pi));
        dq.iter_mut().for_each(|x| *x = rng.gen_range(-10.0..10.0));
        ddq.iter_mut().for_each(|x| *x = rng.gen_range(-50.0..50.0));
        for (j, t) in tau.iter_mut().enumerate() {
            let (lo, hi) = torque_range(&robot, j);
            let raw: f64 = rng.gen_range(-200.0..200.0);
            *t = raw.clamp(lo, hi);
            clamped += usize::from(*t != raw);
        }

        data.reset();
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(&dq);
        set_ctrl(&robot, &mut data, &tau);
        data.forward()?;
        data.full_mass_matrix(&mut full_m);
        chain.mass_matrix(&q, &mut m);
        // MuJoCo's matrix is row-major: compare as the transpose of a column-major read,
        // i.e. element (r, c) against full_m[r * n + c].
        let analytic_rows = m.transpose();
        worst[0].add(analytic_rows.as_slice(), &full_m);
        chain.bias(&q, &dq, &mut out);
        worst[1].add(&out, data.qfrc_bias());
        chain.passive(&q, &dq, &mut out);
        worst[2].add(&out, data.qfrc_passive());
        worst[3].add(&tau, data.qfrc_actuator());
        chain.forward(&q, &dq, &tau, &mut out);
        worst[5].add(&out, data.qacc());

        data.qacc_mut().copy_from_slice(&ddq);
        data.inverse()?;
        chain.inverse(&q, &dq, &ddq, &mut out);
        worst[4].add(&out, data.qfrc_inverse());
    }
    if clamped > 0 {
        notes.push(format!(
            "{clamped} random torques were clamped to their motor's gear x ctrlrange"
        ));
    }

    // Open-loop trajectory, engine against the chain under RK4.
    let profile = OpenLoop::new(&robot, &mut chain);
    let mut rk4 = Rk4::new(n);
    let h = model.timestep_s();
    q.copy_from_slice(&profile.q0);
    dq.fill(0.0);
    data.reset();
    data.qpos_mut().copy_from_slice(&q);
    data.qvel_mut().fill(0.0);
    let steps = (params.trajectory_s / h).round() as usize;
    let mut e_traj = 0.0f64;
    // The arm's own sensitivity: a second analytic copy started PERTURBATION rad away. The two
    // sides differ by rounding at every step (~1e-16); on a chaotic arm that grows past any
    // fixed tolerance although the dynamics agree, so the tolerance follows what the arm does
    // to a rounding-sized difference (see `trajectory_tolerance`).
    let mut twin = chain.clone();
    let (mut q2, mut dq2) = (q.clone(), dq.clone());
    q2.iter_mut().for_each(|x| *x += PERTURBATION_RAD);
    let mut rk4_twin = Rk4::new(n);
    let mut spread = 0.0f64;
    for k in 0..steps {
        profile.torque(k as f64 * h, &mut tau);
        for (j, t) in tau.iter_mut().enumerate() {
            let (lo, hi) = torque_range(&robot, j);
            *t = t.clamp(lo, hi);
        }
        set_ctrl(&robot, &mut data, &tau);
        data.step()?;
        rk4.step(&mut chain, &mut q, &mut dq, &tau, h);
        rk4_twin.step(&mut twin, &mut q2, &mut dq2, &tau, h);
        let apart = q
            .iter()
            .zip(&q2)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, worse);
        spread = worse(spread, apart);
        let diff = q
            .iter()
            .zip(data.qpos())
            .map(|(a, e)| (a - e).abs())
            .fold(0.0, worse);
        e_traj = worse(e_traj, diff);
        if e_traj.is_nan() {
            break;
        }
    }
    let traj_tolerance = trajectory_tolerance(params.traj_tol_rad, spread);
    let chaotic = traj_tolerance > MAX_TRAJ_TOL_RAD;
    if traj_tolerance > params.traj_tol_rad && !chaotic {
        notes.push(format!(
            "trajectory tolerance {traj_tolerance:.1e} rad: over {} s this arm turns a \
             {PERTURBATION_RAD:e} rad change of its start into {spread:.1e} rad",
            params.trajectory_s
        ));
    }
    if chaotic {
        notes.push(format!(
            "trajectory row skipped: over {} s this arm turns a {PERTURBATION_RAD:e} rad change \
             of its start into {spread:.1e} rad (chaotic), so rounding alone decides the \
             trajectory; the state-wise rows carry the check",
            params.trajectory_s
        ));
    }
    let skipped = !model.integrator_is_rk4() || chaotic;
    if !model.integrator_is_rk4() {
        notes.push(format!(
            "trajectory row skipped: the model integrates with {}, the analytic plant with \
             RK4, so their trajectories differ by the schemes' error, not by the dynamics; \
             set integrator=\"RK4\" to compare",
            model.integrator_name()
        ));
    }

    let row = |quantity, unit, worst: Worst| CheckRow {
        quantity,
        unit,
        worst_abs: worst.abs,
        worst_rel: Some(worst.rel),
        tolerance: params.rel_tol,
        skipped: false,
    };
    Ok(CheckReport {
        model: model.path().to_path_buf(),
        trajectory_s: params.trajectory_s,
        dof: n,
        joint_names: robot.joint_names(),
        body_names: robot.bodies.iter().map(|b| b.name.clone()).collect(),
        body_masses: robot.bodies.iter().map(|b| b.mass).collect(),
        gears: robot.actuators.iter().map(|a| a.gear).collect(),
        gravity: robot.gravity.into(),
        integrator: robot.integrator.to_string(),
        timestep_s: h,
        states: params.states,
        seed: params.seed,
        notes,
        rows: vec![
            row("M(q) vs mj_fullM", "kg m²", worst[0]),
            row("C(q,q̇)q̇ + G(q) vs qfrc_bias", "N m", worst[1]),
            row("−D q̇ vs qfrc_passive", "N m", worst[2]),
            row("gear · ctrl vs qfrc_actuator", "N m", worst[3]),
            row("inverse dynamics vs mj_inverse", "N m", worst[4]),
            row("forward dynamics vs qacc", "rad/s²", worst[5]),
            CheckRow {
                quantity: "open-loop trajectory q(t)",
                unit: "rad",
                worst_abs: e_traj,
                worst_rel: None,
                tolerance: traj_tolerance,
                skipped,
            },
        ],
    })
}

/// Start offset (rad, every joint) of the analytic twin that measures the arm's sensitivity.
pub const PERTURBATION_RAD: f64 = 1e-12;

/// Beyond this the trajectory tolerance says too little (rad): the row is skipped, with a note.
/// Below it a dynamics error still shows: a link 1 % too heavy moves the trajectory by
/// centiradians in 2 s.
pub const MAX_TRAJ_TOL_RAD: f64 = 1e-3;

/// The trajectory row's tolerance: the fixed `traj_tol_rad`, or, on an arm that amplifies
/// small differences, a thousand times what it makes of a 1e-15 rad change of its start
/// (`spread` is the twin's largest distance after a [`PERTURBATION_RAD`] change, scaled
/// linearly). Rounding differs between the two sides by about 1e-16 rad at every step, so a
/// dynamics error has to stand out above that by three orders of magnitude to fail the row.
pub fn trajectory_tolerance(traj_tol_rad: f64, spread: f64) -> f64 {
    let rounding = spread * (1e-15 / PERTURBATION_RAD);
    traj_tol_rad.max(1e3 * rounding)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_trajectory_tolerance_follows_the_arms_sensitivity() {
        // A calm arm keeps the fixed tolerance: 1e-12 rad apart after a 1e-12 rad offset.
        assert_eq!(trajectory_tolerance(1e-9, 1e-12), 1e-9);
        // One that grows the offset 1e6-fold gets 1e3 × 1e-15 × 1e6 = 1e-6 rad.
        assert!((trajectory_tolerance(1e-9, 1e-6) - 1e-6).abs() < 1e-18);
        // A twin that blew up widens nothing: the row is judged at the fixed tolerance (and
        // fails on its own NaN).
        assert_eq!(trajectory_tolerance(1e-9, f64::NAN), 1e-9);
    }

    #[test]
    fn a_nan_error_is_never_hidden() {
        assert!(worse(0.0, f64::NAN).is_nan());
        assert!(worse(f64::NAN, 1.0).is_nan());
        assert_eq!(worse(1.0, 2.0), 2.0);
        let mut w = Worst::default();
        w.add(&[1.0, f64::NAN], &[1.0, 2.0]);
        w.add(&[1.0, 2.0], &[1.0, 2.0]);
        assert!(w.abs.is_nan() && w.rel.is_nan());
        let row = CheckRow {
            quantity: "x",
            unit: "",
            worst_abs: w.abs,
            worst_rel: Some(w.rel),
            tolerance: 1.0,
            skipped: false,
        };
        assert!(!row.pass());
    }

    #[test]
    fn relative_error_is_scaled_by_the_engine_value() {
        let mut w = Worst::default();
        w.add(&[101.0, 0.0], &[100.0, 0.0]);
        assert_eq!(w.abs, 1.0);
        assert!((w.rel - 0.01).abs() < 1e-15);
    }
}

/// An error that kept the check from running to the end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckError {
    /// The model is not an arm the analytic side can mirror.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The engine raised a warning.
    #[error(transparent)]
    Engine(#[from] MjError),
    /// The parameters cannot make a check (no states, a non-positive duration or tolerance).
    #[error("invalid check parameters: {0}")]
    Params(String),
}
