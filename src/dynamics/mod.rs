//! Analytic rigid-body dynamics of a serial arm, and the RK4 integrator of the analytic plant.
//!
//! Equations of motion, in MuJoCo's terms:
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_passive,      τ_passive = −D q̇
//! ```
//!
//! * M(q) is the joint-space inertia including the armature on its diagonal (as `mj_fullM`);
//! * bias = C(q, q̇) q̇ + G(q) is MuJoCo's `qfrc_bias`;
//! * τ_passive = −D q̇ (D = diag of joint damping) is MuJoCo's `qfrc_passive`;
//! * inverse = M q̈ + bias − τ_passive is `mj_inverse`'s `qfrc_inverse`;
//! * forward: q̈ = M⁻¹ (τ + τ_passive − bias), MuJoCo's `qacc`.
//!
//! Two implementations:
//!
//! * [`two_link::TwoLink`]: the closed form of the paper's planar arm ([`ArmParams`]), the
//!   test oracle;
//! * [`chain::Chain`]: any serial chain of hinges ([`crate::robot::Robot`]), by recursive
//!   Newton–Euler (bias, inverse) and the composite-rigid-body algorithm (M).

use nalgebra::DMatrix;

pub mod chain;
pub mod payload;
pub mod two_link;

pub use chain::Chain;
pub use payload::PayloadSpec;
pub use two_link::{ArmParams, TwoLink};

/// Rigid-body dynamics of an arm with [`Dynamics::dof`] joints:
/// M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_passive, τ_passive = −D q̇ (MuJoCo's `qfrc_passive`);
/// M includes the armature (as `mj_fullM` does); bias = C q̇ + G (`qfrc_bias`);
/// inverse = M q̈ + bias − passive (`mj_inverse`'s `qfrc_inverse`).
///
/// Slices hold one value per joint, root to tip. Implementations allocate nothing in these
/// methods; they panic on slices or matrices of the wrong size (a programming error).
pub trait Dynamics: Send + std::fmt::Debug {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Joint-space inertia M(q), armature included, into the dof × dof matrix `m`.
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>);
    /// Bias torques C(q, q̇) q̇ + G(q) (N m), MuJoCo's `qfrc_bias`.
    fn bias(&mut self, q: &[f64], dq: &[f64], out: &mut [f64]);
    /// Passive torques −D q̇ (N m), MuJoCo's `qfrc_passive`.
    fn passive(&self, q: &[f64], dq: &[f64], out: &mut [f64]);
    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) − τ_passive (N m).
    fn inverse(&mut self, q: &[f64], dq: &[f64], ddq: &[f64], tau: &mut [f64]);
    /// Forward dynamics q̈ = M(q)⁻¹ (τ + τ_passive − C(q, q̇) q̇ − G(q)) (rad/s²).
    fn forward(&mut self, q: &[f64], dq: &[f64], tau: &[f64], ddq: &mut [f64]);
    /// Kinetic + potential energy (potential relative to any fixed reference), for invariant
    /// tests (J).
    fn energy(&mut self, q: &[f64], dq: &[f64]) -> f64;

    /// A payload on the body that joint `payload.joint` moves (a scenario): its mass grows by
    /// `mass_kg` (kg, at its centre of mass) and its rotational inertia about the centre of
    /// mass becomes `inertia_factor` · I + `inertia_iso_kgm2` · 1 (kg m²). `false`: this
    /// model cannot change (the default).
    fn add_payload(&mut self, payload: &PayloadSpec) -> bool {
        let _ = payload;
        false
    }
    /// Sets the viscous damping D of joint `joint` (N m s/rad; a scenario). `false`: this model
    /// cannot (the default).
    fn set_damping(&mut self, joint: usize, damping: f64) -> bool {
        let _ = (joint, damping);
        false
    }
    /// The parameters the scenario mutators change, for a snapshot (empty by default).
    fn params(&self, into: &mut Vec<f64>) {
        into.clear();
    }
    /// Restores parameters saved by [`Dynamics::params`] of the same model.
    fn set_params(&mut self, from: &[f64]) {
        let _ = from;
    }
}

/// Classical fourth-order Runge–Kutta on (q, q̇) with τ held over the step, allocation-free
/// (its workspace is sized once in [`Rk4::new`]). With f(q, q̇) = forward(q, q̇, τ):
///
/// ```text
/// k1 = (q̇, f(q, q̇))
/// k2 = f at (q, q̇) + h/2 k1,   k3 = f at (q, q̇) + h/2 k2,   k4 = f at (q, q̇) + h k3
/// (q, q̇) += h/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
///
/// the scheme of MuJoCo's `integrator="RK4"` for hinge joints.
#[derive(Debug, Clone)]
pub struct Rk4 {
    q: Vec<f64>,
    dq: Vec<f64>,
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
}

impl Rk4 {
    /// Workspace for `dof` joints.
    pub fn new(dof: usize) -> Self {
        let z = || vec![0.0; dof];
        Rk4 {
            q: z(),
            dq: z(),
            kq: [z(), z(), z(), z()],
            kv: [z(), z(), z(), z()],
        }
    }

    /// Advances (q, q̇) by one step of `h` seconds with the joint torques `tau` held.
    ///
    /// # Panics
    /// If the slices' lengths differ from the `dof` this workspace was made for.
    pub fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &mut [f64],
        dq: &mut [f64],
        tau: &[f64],
        h: f64,
    ) {
        let n = self.q.len();
        assert!(
            q.len() == n && dq.len() == n && tau.len() == n,
            "Rk4::step: expected {n} values per slice"
        );
        let stage = [0.0, 0.5 * h, 0.5 * h, h];
        for (s, &c) in stage.iter().enumerate() {
            if s == 0 {
                self.q.copy_from_slice(q);
                self.dq.copy_from_slice(dq);
            } else {
                for i in 0..n {
                    self.q[i] = q[i] + c * self.kq[s - 1][i];
                    self.dq[i] = dq[i] + c * self.kv[s - 1][i];
                }
            }
            self.kq[s].copy_from_slice(&self.dq);
            dynamics.forward(&self.q, &self.dq, tau, &mut self.kv[s]);
        }
        let w = h / 6.0;
        for i in 0..n {
            q[i] += (self.kq[0][i] + 2.0 * self.kq[1][i] + 2.0 * self.kq[2][i] + self.kq[3][i]) * w;
            dq[i] +=
                (self.kv[0][i] + 2.0 * self.kv[1][i] + 2.0 * self.kv[2][i] + self.kv[3][i]) * w;
        }
    }
}

/// In-place Cholesky factorisation A = L Lᵀ of a symmetric positive definite matrix: the lower
/// triangle of `a` is overwritten by L (the strict upper triangle is left as is). Returns
/// `false`, leaving `a` partly factored, when a pivot is not positive (or NaN).
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solves L Lᵀ x = b in place (`x` holds b on entry), with L the lower triangle left by
/// [`cholesky_in_place`].
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        // A = [[4, 2, 0.4], [2, 5, 1], [0.4, 1, 3]], x = (1, −2, 0.5).
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0]);
        let x = nalgebra::DVector::from_row_slice(&[1.0, -2.0, 0.5]);
        let b = &a * &x;
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l));
        let mut sol = b.as_slice().to_vec();
        cholesky_solve_in_place(&l, &mut sol);
        for i in 0..3 {
            assert!((sol[i] - x[i]).abs() < 1e-14, "{sol:?}");
        }
    }

    #[test]
    fn cholesky_refuses_an_indefinite_matrix() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut a));
        let mut nan = DMatrix::from_element(1, 1, f64::NAN);
        assert!(!cholesky_in_place(&mut nan));
    }

    #[test]
    fn rk4_is_fourth_order_on_a_harmonic_oscillator() {
        // q̈ = −q: one period at two step sizes; the error ratio is about 2⁴.
        #[derive(Debug)]
        struct Spring;
        impl Dynamics for Spring {
            fn dof(&self) -> usize {
                1
            }
            fn mass_matrix(&mut self, _: &[f64], m: &mut DMatrix<f64>) {
                m[(0, 0)] = 1.0;
            }
            fn bias(&mut self, q: &[f64], _: &[f64], out: &mut [f64]) {
                out[0] = q[0];
            }
            fn passive(&self, _: &[f64], _: &[f64], out: &mut [f64]) {
                out[0] = 0.0;
            }
            fn inverse(&mut self, q: &[f64], _: &[f64], ddq: &[f64], tau: &mut [f64]) {
                tau[0] = ddq[0] + q[0];
            }
            fn forward(&mut self, q: &[f64], _: &[f64], tau: &[f64], ddq: &mut [f64]) {
                ddq[0] = tau[0] - q[0];
            }
            fn energy(&mut self, q: &[f64], dq: &[f64]) -> f64 {
                0.5 * (q[0] * q[0] + dq[0] * dq[0])
            }
        }
        let error = |steps: usize| {
            let h = 2.0 * std::f64::consts::PI / steps as f64;
            let (mut q, mut dq) = ([1.0], [0.0]);
            let mut rk4 = Rk4::new(1);
            for _ in 0..steps {
                rk4.step(&mut Spring, &mut q, &mut dq, &[0.0], h);
            }
            ((q[0] - 1.0).powi(2) + dq[0].powi(2)).sqrt()
        };
        let ratio = error(50) / error(100);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }
}
