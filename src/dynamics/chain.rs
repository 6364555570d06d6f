//! Dynamics of any serial chain of hinges ([`Robot`]), mirroring MuJoCo 2.2's smooth dynamics.
//!
//! All vectors are in world coordinates (MuJoCo's convention), so the algorithms are the
//! world-frame forms of the classical recursions:
//!
//! * **Kinematics** (as `mj_kinematics`): body frame = parent frame ∘ (body_pos, body_quat);
//!   for a hinge with anchor a (`jnt_pos`) and unit axis u (`jnt_axis`), both in the body frame,
//!   `x = R a + p` (the world anchor, before the joint rotation), then
//!   `R ← R · Rot(u, q − qpos0)`, `p ← x − R a`; the world axis is s = R u and the centre of
//!   mass c = p + R c_body, the world inertia about c is I = R I_body Rᵀ.
//! * **Recursive Newton–Euler** (Luh–Walker–Paul, world frame, base acceleration −g to
//!   account for gravity). Outward, for body i with parent P and hinge (s, x):
//!   `ω_i = ω_P + s q̇`, `α_i = α_P + s q̈ + ω_P × s q̇`; the anchor x moves with P:
//!   `a_x = a_P + α_P × (x − p_P) + ω_P × (ω_P × (x − p_P))`, and the body origin with i:
//!   `a_i = a_x + α_i × (p_i − x) + ω_i × (ω_i × (p_i − x))`. Inward: at the centre of mass
//!   `a_c = a_i + α_i × d + ω_i × (ω_i × d)`, d = c − p_i; the force and moment (about p_i)
//!   the parent exerts are `f_i = m a_c + Σ_children f_k`,
//!   `n_i = I α_i + ω_i × I ω_i + d × m a_c + Σ_children (n_k + (p_k − p_i) × f_k)`, and the
//!   joint torque is `τ = s · (n_i + (p_i − x) × f_i)`. With q̈ = 0 this is the bias
//!   C(q, q̇) q̇ + G(q) (`qfrc_bias`); with q̈ it is M q̈ + bias without the armature.
//! * **Composite rigid body algorithm** for M(q): the subtree of body i lumped into one body
//!   (mass m̃, centre c̃, inertia Ĩ about c̃, combined inward by the parallel-axis theorem).
//!   A unit q̈_j from rest without gravity needs `F = m̃ s_j × (c̃ − x_j)` and `N = Ĩ s_j`
//!   (about c̃), transmitted unchanged to every ancestor joint k:
//!   `M_kj = M_jk = s_k · (N + (c̃ − x_k) × F)`. The armature is added on the diagonal (as
//!   `mj_fullM` returns it).
//! * **Forward dynamics**: q̈ = M⁻¹ (τ − D q̇ − bias) by an in-place Cholesky factorisation.
//!
//! Every trait method works in a workspace sized in [`Chain::new`] and allocates nothing.

use nalgebra::{DMatrix, Matrix3, Rotation3, Unit, Vector3};

use super::payload::PayloadSpec;
use super::{cholesky_in_place, cholesky_solve_in_place, Dynamics};
use crate::mujoco::Model;
use crate::robot::{ModelError, Robot};

/// A hinge as the chain uses it, in the body frame.
#[derive(Debug, Clone)]
struct Hinge {
    /// Index in the robot's joints (= its q index).
    index: usize,
    axis: Unit<Vector3<f64>>,
    anchor: Vector3<f64>,
    qpos0: f64,
}

/// Constant parameters of one body, in its own frame.
#[derive(Debug, Clone)]
struct Link {
    parent: Option<usize>,
    pos: Vector3<f64>,
    rot: Matrix3<f64>,
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    joint: Option<Hinge>,
}

/// Per-body workspace, world frame.
#[derive(Debug, Clone, Copy, Default)]
struct State {
    /// Orientation.
    r: Matrix3<f64>,
    /// Origin of the body frame.
    p: Vector3<f64>,
    /// Centre of mass.
    c: Vector3<f64>,
    /// Inertia about the centre of mass.
    inertia: Matrix3<f64>,
    /// Joint axis (zero without a joint).
    s: Vector3<f64>,
    /// Joint anchor (the origin without a joint).
    x: Vector3<f64>,
    /// Angular velocity and acceleration.
    w: Vector3<f64>,
    dw: Vector3<f64>,
    /// Linear velocity and acceleration of the origin p.
    v: Vector3<f64>,
    a: Vector3<f64>,
    /// Force and moment about p that the parent exerts on the subtree.
    f: Vector3<f64>,
    n: Vector3<f64>,
    /// Composite body of the subtree: mass, centre of mass, inertia about it.
    cm: f64,
    cc: Vector3<f64>,
    ci: Matrix3<f64>,
}

/// The analytic dynamics of a [`Robot`]: recursive Newton–Euler for the bias and inverse
/// dynamics, the composite-rigid-body algorithm for M(q), Cholesky for forward dynamics. See
/// the module docs for the equations.
///
/// ```
/// use smfel::dynamics::{Chain, Dynamics};
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
/// let model = smfel::mujoco::Model::from_xml(path)?;
/// let mut chain = Chain::from_model(&model)?;
/// let mut g = [0.0; 2];
/// chain.bias(&[0.0, 0.0], &[0.0, 0.0], &mut g);
/// // Stretched out horizontally: τ1 = (m1 l1 + m2 (l1 + l2)) g.
/// assert!((g[0] - (10.0 * 0.5 + 8.0 * 1.0) * 9.81).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Chain {
    robot: Robot,
    links: Vec<Link>,
    /// Body of each joint.
    joint_body: Vec<usize>,
    armature: Vec<f64>,
    damping: Vec<f64>,
    gravity: Vector3<f64>,
    state: Vec<State>,
    /// Workspace: M(q) and its Cholesky factor.
    chol: DMatrix<f64>,
}

impl Chain {
    /// The dynamics of `robot` as read (damping counts only when passive forces are on).
    pub fn new(robot: &Robot) -> Chain {
        let links = robot
            .bodies
            .iter()
            .map(|b| Link {
                parent: b.parent,
                pos: b.pos,
                rot: b.quat.to_rotation_matrix().into_inner(),
                mass: b.mass,
                com: b.com,
                inertia: b.inertia,
                joint: b.joint.map(|j| Hinge {
                    index: j,
                    axis: Unit::new_normalize(robot.joints[j].axis),
                    anchor: robot.joints[j].anchor,
                    qpos0: robot.joints[j].qpos0,
                }),
            })
            .collect();
        let n = robot.dof();
        Chain {
            links,
            joint_body: robot.joints.iter().map(|j| j.body).collect(),
            armature: robot.joints.iter().map(|j| j.armature).collect(),
            damping: (0..n).map(|j| robot.effective_damping(j)).collect(),
            gravity: robot.gravity,
            state: vec![State::default(); robot.bodies.len()],
            chol: DMatrix::zeros(n, n),
            robot: robot.clone(),
        }
    }

    /// Reads the robot from `model` and checks that the analytic model mirrors its smooth
    /// dynamics: [`Robot::from_model`] followed by [`Robot::check_smooth`]. The engine's
    /// constraints ([`Robot::constraints`]: friction loss, joint limits, contacts) are left
    /// out: the chain is exact wherever none acts, and off by at most `frictionloss` N m per
    /// joint where friction loss does (what τ*, a model-based controller's belief and the
    /// design need); the analytic plant and `smfel check` refuse or disable them
    /// ([`Robot::check_analytic`]).
    pub fn from_model(model: &Model) -> Result<Chain, ModelError> {
        let robot = Robot::from_model(model)?;
        robot.check_smooth(model)?;
        Ok(Chain::new(&robot))
    }

    /// The robot this model believes in (with any [`Chain::scale_link`] applied).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Scales the mass and the rotational inertia of the body that carries joint `joint` by
    /// `factor`: a model-based controller's wrong belief about a link (its centre of mass
    /// stays where it is).
    ///
    /// # Panics
    /// If `joint >= dof()`.
    pub fn scale_link(&mut self, joint: usize, factor: f64) {
        let b = self.joint_body[joint];
        self.links[b].mass *= factor;
        self.links[b].inertia *= factor;
        self.robot.bodies[b].mass *= factor;
        self.robot.bodies[b].inertia *= factor;
    }

    /// Damping D of joint `joint` as the model believes it (N m s/rad), before the passive
    /// flag: what [`Dynamics::set_damping`] last set, or the model's.
    pub fn damping_nominal(&self, joint: usize) -> f64 {
        self.robot.joints[joint].damping
    }

    fn check_len(&self, what: &str, s: &[f64]) {
        let n = self.joint_body.len();
        assert!(
            s.len() == n,
            "Chain: {what} has {} values, expected {n}",
            s.len()
        );
    }

    /// Forward kinematics (see the module docs): frames, axes, anchors, centres of mass and
    /// world inertias of every body at `q`.
    fn kinematics(&mut self, q: &[f64]) {
        self.check_len("q", q);
        for i in 0..self.links.len() {
            let link = &self.links[i];
            let (rp, pp) = match link.parent {
                Some(p) => (self.state[p].r, self.state[p].p),
                None => (Matrix3::identity(), Vector3::zeros()),
            };
            let mut r = rp * link.rot;
            let mut p = pp + rp * link.pos;
            let (s, x) = match &link.joint {
                Some(h) => {
                    let x = r * h.anchor + p;
                    r *= Rotation3::from_axis_angle(&h.axis, q[h.index] - h.qpos0).into_inner();
                    p = x - r * h.anchor;
                    (r * h.axis.into_inner(), x)
                }
                None => (Vector3::zeros(), p),
            };
            let st = &mut self.state[i];
            st.r = r;
            st.p = p;
            st.s = s;
            st.x = x;
            st.c = p + r * link.com;
            st.inertia = r * link.inertia * r.transpose();
        }
    }

    /// Outward pass of Newton–Euler: angular velocity/acceleration and linear
    /// velocity/acceleration of every body origin; `ddq = None` means q̈ = 0. The base
    /// accelerates at −g when `gravity`.
    fn motion(&mut self, dq: &[f64], ddq: Option<&[f64]>, gravity: bool) {
        self.check_len("dq", dq);
        let base_a = if gravity {
            -self.gravity
        } else {
            Vector3::zeros()
        };
        for i in 0..self.links.len() {
            let (wp, dwp, vp, ap, pp) = match self.links[i].parent {
                Some(p) => {
                    let s = &self.state[p];
                    (s.w, s.dw, s.v, s.a, s.p)
                }
                None => (
                    Vector3::zeros(),
                    Vector3::zeros(),
                    Vector3::zeros(),
                    base_a,
                    Vector3::zeros(),
                ),
            };
            let st = &mut self.state[i];
            // The anchor x is a point of the parent.
            let rx = st.x - pp;
            let vx = vp + wp.cross(&rx);
            let ax = ap + dwp.cross(&rx) + wp.cross(&wp.cross(&rx));
            let (w, dw) = match self.links[i].joint {
                Some(Hinge { index: j, .. }) => {
                    let sq = st.s * dq[j];
                    let sqq = st.s * ddq.map_or(0.0, |a| a[j]);
                    (wp + sq, dwp + sqq + wp.cross(&sq))
                }
                None => (wp, dwp),
            };
            let d = st.p - st.x;
            st.w = w;
            st.dw = dw;
            st.v = vx + w.cross(&d);
            st.a = ax + dw.cross(&d) + w.cross(&w.cross(&d));
        }
    }

    /// Inward pass of Newton–Euler into `tau` (one torque per joint), after
    /// [`Chain::motion`].
    fn forces(&mut self, tau: &mut [f64]) {
        self.check_len("tau", tau);
        for st in &mut self.state {
            st.f = Vector3::zeros();
            st.n = Vector3::zeros();
        }
        for i in (0..self.links.len()).rev() {
            let link = &self.links[i];
            let st = self.state[i];
            let d = st.c - st.p;
            let ac = st.a + st.dw.cross(&d) + st.w.cross(&st.w.cross(&d));
            let force = ac * link.mass;
            let moment = st.inertia * st.dw + st.w.cross(&(st.inertia * st.w)) + d.cross(&force);
            let f = st.f + force;
            let n = st.n + moment;
            self.state[i].f = f;
            self.state[i].n = n;
            if let Some(h) = &link.joint {
                tau[h.index] = st.s.dot(&(n + (st.p - st.x).cross(&f)));
            }
            if let Some(p) = link.parent {
                let lever = st.p - self.state[p].p;
                self.state[p].f += f;
                self.state[p].n += n + lever.cross(&f);
            }
        }
    }
}

/// −[d]ײ = |d|² 1 − d dᵀ: the parallel-axis term of a unit mass at offset d.
fn parallel_axis(d: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * d.norm_squared() - d * d.transpose()
}

impl Dynamics for Chain {
    fn dof(&self) -> usize {
        self.joint_body.len()
    }

    fn add_payload(&mut self, p: &PayloadSpec) -> bool {
        let b = self.joint_body[p.joint];
        let iso = Matrix3::identity() * p.inertia_iso_kgm2;
        self.links[b].mass += p.mass_kg;
        self.links[b].inertia = self.links[b].inertia * p.inertia_factor + iso;
        self.robot.bodies[b].mass = self.links[b].mass;
        self.robot.bodies[b].inertia = self.links[b].inertia;
        true
    }

    fn set_damping(&mut self, joint: usize, damping: f64) -> bool {
        self.robot.joints[joint].damping = damping;
        self.damping[joint] = self.robot.effective_damping(joint);
        true
    }

    fn params(&self, into: &mut Vec<f64>) {
        into.clear();
        for link in &self.links {
            into.push(link.mass);
            into.extend_from_slice(link.inertia.as_slice());
        }
        for j in &self.robot.joints {
            into.push(j.damping);
        }
    }

    fn set_params(&mut self, from: &[f64]) {
        let nb = self.links.len();
        if from.len() != nb * 10 + self.joint_body.len() {
            return;
        }
        for (b, chunk) in from[..nb * 10].chunks_exact(10).enumerate() {
            self.links[b].mass = chunk[0];
            self.links[b].inertia.copy_from_slice(&chunk[1..]);
            self.robot.bodies[b].mass = chunk[0];
            self.robot.bodies[b].inertia = self.links[b].inertia;
        }
        for (j, &d) in from[nb * 10..].iter().enumerate() {
            self.set_damping(j, d);
        }
    }

    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        let n = self.dof();
        assert!(m.shape() == (n, n), "Chain: M must be {n} x {n}");
        self.kinematics(q);
        // Composite bodies, inward (children have larger indices than their parents).
        for (i, link) in self.links.iter().enumerate() {
            let st = &mut self.state[i];
            st.cm = link.mass;
            st.cc = st.c;
            st.ci = st.inertia;
        }
        for i in (0..self.links.len()).rev() {
            if let Some(p) = self.links[i].parent {
                let child = self.state[i];
                let parent = &mut self.state[p];
                if child.cm > 0.0 {
                    let mass = parent.cm + child.cm;
                    let c = (parent.cc * parent.cm + child.cc * child.cm) / mass;
                    parent.ci += child.ci
                        + parallel_axis(&(parent.cc - c)) * parent.cm
                        + parallel_axis(&(child.cc - c)) * child.cm;
                    parent.cm = mass;
                    parent.cc = c;
                } else {
                    parent.ci += child.ci;
                }
            }
        }
        for j in 0..n {
            let b = self.joint_body[j];
            let st = &self.state[b];
            let force = st.s.cross(&(st.cc - st.x)) * st.cm;
            let moment = st.ci * st.s;
            let mut k = Some(b);
            while let Some(i) = k {
                let anc = &self.state[i];
                if let Some(Hinge { index: ji, .. }) = self.links[i].joint {
                    let mij = anc.s.dot(&(moment + (st.cc - anc.x).cross(&force)));
                    m[(ji, j)] = mij;
                    m[(j, ji)] = mij;
                }
                k = self.links[i].parent;
            }
            m[(j, j)] += self.armature[j];
        }
    }

    fn bias(&mut self, q: &[f64], dq: &[f64], out: &mut [f64]) {
        self.kinematics(q);
        self.motion(dq, None, true);
        self.forces(out);
    }

    fn passive(&self, _q: &[f64], dq: &[f64], out: &mut [f64]) {
        self.check_len("dq", dq);
        self.check_len("passive", out);
        for ((o, d), v) in out.iter_mut().zip(&self.damping).zip(dq) {
            *o = -d * v;
        }
    }

    fn inverse(&mut self, q: &[f64], dq: &[f64], ddq: &[f64], tau: &mut [f64]) {
        self.check_len("ddq", ddq);
        self.kinematics(q);
        self.motion(dq, Some(ddq), true);
        self.forces(tau);
        for j in 0..tau.len() {
            tau[j] += self.armature[j] * ddq[j] + self.damping[j] * dq[j];
        }
    }

    fn forward(&mut self, q: &[f64], dq: &[f64], tau: &[f64], ddq: &mut [f64]) {
        self.check_len("tau", tau);
        self.check_len("ddq", ddq);
        let mut chol = std::mem::replace(&mut self.chol, DMatrix::zeros(0, 0));
        self.mass_matrix(q, &mut chol);
        // ddq ← τ + τ_passive − bias, then solve M ddq = rhs.
        self.motion(dq, None, true);
        self.forces(ddq);
        for j in 0..ddq.len() {
            ddq[j] = tau[j] - self.damping[j] * dq[j] - ddq[j];
        }
        if cholesky_in_place(&mut chol) {
            cholesky_solve_in_place(&chol, ddq);
        } else {
            ddq.fill(f64::NAN);
        }
        self.chol = chol;
    }

    fn energy(&mut self, q: &[f64], dq: &[f64]) -> f64 {
        self.kinematics(q);
        self.motion(dq, None, false);
        let mut e = 0.0;
        for (link, st) in self.links.iter().zip(&self.state) {
            let vc = st.v + st.w.cross(&(st.c - st.p));
            e += 0.5 * link.mass * vc.norm_squared() + 0.5 * st.w.dot(&(st.inertia * st.w));
            e -= link.mass * self.gravity.dot(&st.c);
        }
        for (a, v) in self.armature.iter().zip(dq) {
            e += 0.5 * a * v * v;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3};

    use super::*;
    use crate::robot::{Actuator, Body, Joint};

    fn joint(body: usize, axis: Vector3<f64>, anchor: Vector3<f64>, qpos0: f64) -> Joint {
        Joint {
            name: format!("j{body}"),
            id: body,
            body,
            qpos_adr: body,
            dof_adr: body,
            axis: axis.normalize(),
            anchor,
            qpos0,
            damping: 0.0,
            armature: 0.0,
            stiffness: 0.0,
            frictionloss: 0.0,
            limited: false,
        }
    }

    /// A hand-made robot of `n` bodies, one hinge each, with skewed axes, rotated frames,
    /// offset anchors and full inertias.
    fn spatial(n: usize, damping: f64) -> Robot {
        let mut bodies = Vec::new();
        let mut joints = Vec::new();
        for i in 0..n {
            let k = i as f64;
            let a = Matrix3::new(0.3, 0.1, 0.0, 0.05, 0.2, 0.1, 0.0, 0.02, 0.25) * (1.0 + k);
            bodies.push(Body {
                name: format!("b{i}"),
                id: i + 1,
                parent: i.checked_sub(1),
                pos: Vector3::new(0.3, 0.05 * k, 0.1),
                quat: UnitQuaternion::from_euler_angles(0.3 * k, -0.2, 0.1 + k),
                mass: 1.0 + 0.5 * k,
                com: Vector3::new(0.1, 0.02, -0.03 * k),
                inertia: a * a.transpose() * 0.1 + Matrix3::identity() * 0.01,
                joint: Some(i),
            });
            let mut j = joint(
                i,
                Vector3::new(0.2 * k, 1.0, 0.3 - 0.1 * k),
                Vector3::new(0.01, -0.02 * k, 0.03),
                0.1 * k,
            );
            j.damping = damping;
            j.armature = 0.01 * k;
            joints.push(j);
        }
        Robot {
            path: PathBuf::from("hand-made"),
            actuators: (0..n)
                .map(|j| Actuator {
                    name: format!("m{j}"),
                    id: j,
                    joint: j,
                    gear: 1.0,
                    ctrl_range: None,
                })
                .collect(),
            bodies,
            joints,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            passive: true,
            timestep_s: 1e-3,
            integrator: "RK4",
        }
    }

    #[test]
    fn a_pendulum_by_hand() {
        // One body, hinge about +y through the origin, centre of mass at (l, 0, 0) at q = 0.
        // Rotation by q about +y puts it at (l cos q, 0, −l sin q): M = m l² + I_yy, and with
        // V = m g z = −m g l sin q, G = dV/dq = −m g l cos q.
        let mut robot = spatial(1, 0.0);
        let (m, l, iyy) = (2.0, 0.4, 0.03);
        robot.bodies[0].pos = Vector3::zeros();
        robot.bodies[0].quat = UnitQuaternion::identity();
        robot.bodies[0].mass = m;
        robot.bodies[0].com = Vector3::new(l, 0.0, 0.0);
        robot.bodies[0].inertia = Matrix3::from_diagonal(&Vector3::new(0.01, iyy, 0.02));
        robot.joints[0] = joint(0, Vector3::y(), Vector3::zeros(), 0.0);
        let mut chain = Chain::new(&robot);
        let q = 0.7;
        let mut mm = DMatrix::zeros(1, 1);
        chain.mass_matrix(&[q], &mut mm);
        assert!((mm[(0, 0)] - (m * l * l + iyy)).abs() < 1e-14);
        let mut g = [0.0];
        chain.bias(&[q], &[0.0], &mut g);
        assert!((g[0] + m * 9.81 * l * q.cos()).abs() < 1e-12, "{g:?}");
        // No Coriolis term for one joint: bias does not depend on q̇.
        let mut g2 = [0.0];
        chain.bias(&[q], &[3.0], &mut g2);
        assert!((g2[0] - g[0]).abs() < 1e-12);
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_matches_kinetic_energy() {
        let mut chain = Chain::new(&spatial(5, 0.0));
        let mut m = DMatrix::zeros(5, 5);
        for k in 0..20 {
            let q: Vec<f64> = (0..5).map(|j| 0.37 * (k * (j + 1)) as f64).collect();
            let dq: Vec<f64> = (0..5)
                .map(|j| (j as f64 - 2.0) * 0.9 + k as f64 * 0.1)
                .collect();
            chain.mass_matrix(&q, &mut m);
            assert!((&m - m.transpose()).amax() < 1e-15);
            assert!(m.clone().cholesky().is_some());
            // ½ q̇ᵀ M q̇ equals the kinetic energy summed over bodies (energy without gravity).
            let dqv = nalgebra::DVector::from_row_slice(&dq);
            let kinetic = 0.5 * dqv.dot(&(&m * &dqv));
            let potential = chain.energy(&q, &[0.0; 5]);
            let total = chain.energy(&q, &dq);
            assert!(
                (total - potential - kinetic).abs() < 1e-12 * kinetic.max(1.0),
                "{total} {potential} {kinetic}"
            );
        }
    }

    #[test]
    fn forward_inverts_inverse_with_damping_and_armature() {
        let mut chain = Chain::new(&spatial(4, 0.7));
        let (q, dq, ddq) = (
            [0.3, -1.2, 2.0, 0.4],
            [1.5, -0.4, 0.2, 2.0],
            [-3.0, 7.0, 1.0, -2.0],
        );
        let mut tau = [0.0; 4];
        chain.inverse(&q, &dq, &ddq, &mut tau);
        let mut back = [0.0; 4];
        chain.forward(&q, &dq, &tau, &mut back);
        for j in 0..4 {
            assert!((back[j] - ddq[j]).abs() < 1e-10, "{back:?}");
        }
        // inverse = M q̈ + bias − passive.
        let mut m = DMatrix::zeros(4, 4);
        chain.mass_matrix(&q, &mut m);
        let (mut bias, mut passive) = ([0.0; 4], [0.0; 4]);
        chain.bias(&q, &dq, &mut bias);
        chain.passive(&q, &dq, &mut passive);
        let mddq = &m * nalgebra::DVector::from_row_slice(&ddq);
        for j in 0..4 {
            let expected = mddq[j] + bias[j] - passive[j];
            assert!((tau[j] - expected).abs() < 1e-10 * expected.abs().max(1.0));
        }
    }

    #[test]
    fn power_balance_de_dt_equals_joint_power() {
        // dE/dt = q̇ᵀ (τ + τ_passive) along the exact motion, so Coriolis terms do no work.
        let mut chain = Chain::new(&spatial(4, 0.3));
        let (q, dq, tau) = (
            [0.7, 0.9, -0.5, 1.1],
            [-2.0, 3.0, 1.0, -0.5],
            [1.0, -2.0, 0.5, 0.3],
        );
        let mut ddq = [0.0; 4];
        chain.forward(&q, &dq, &tau, &mut ddq);
        let mut passive = [0.0; 4];
        chain.passive(&q, &dq, &mut passive);
        let power: f64 = (0..4).map(|j| dq[j] * (tau[j] + passive[j])).sum();
        let h = 1e-6;
        let mut e = |s: f64| {
            let qs: Vec<f64> = (0..4)
                .map(|j| q[j] + dq[j] * s + 0.5 * ddq[j] * s * s)
                .collect();
            let vs: Vec<f64> = (0..4).map(|j| dq[j] + ddq[j] * s).collect();
            chain.energy(&qs, &vs)
        };
        let de_dt = (e(h) - e(-h)) / (2.0 * h);
        assert!(
            (de_dt - power).abs() < 1e-5 * power.abs().max(1.0),
            "{de_dt} vs {power}"
        );
    }

    #[test]
    fn scale_link_scales_mass_and_inertia_of_that_body_only() {
        let robot = spatial(3, 0.0);
        let mut chain = Chain::new(&robot);
        chain.scale_link(1, 1.5);
        assert_eq!(chain.robot().bodies[1].mass, robot.bodies[1].mass * 1.5);
        assert_eq!(
            chain.robot().bodies[1].inertia,
            robot.bodies[1].inertia * 1.5
        );
        assert_eq!(chain.robot().bodies[0], robot.bodies[0]);
        assert_eq!(chain.robot().bodies[2], robot.bodies[2]);
    }
}
