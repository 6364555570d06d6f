//! Theorem 2.2 of the paper checked against the bounds measured along a run.

use serde::{Deserialize, Serialize};

use crate::control::fel::TheoremBounds;
use crate::log::JointMetrics;

/// Theorem 2.2 checked against the bounds measured along a run, for one joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TheoremCheck {
    /// The measured bounds (5)–(7).
    pub bounds: TheoremBounds,
    /// Hidden neurons n.
    pub n_hidden: usize,
    /// α.
    #[serde(with = "crate::nonfinite::number")]
    pub alpha: f64,
    /// Right-hand side of (11): n B_A B_W1 B_Ẋ B_W2 + B_τ̇.
    #[serde(with = "crate::nonfinite::number")]
    pub condition_11_rhs: f64,
    /// Whether α exceeded it, i.e. the theorem's sufficient condition held.
    pub condition_11_holds: bool,
    /// |s_c(0)|, taken at the reaching start (N m).
    #[serde(default, with = "crate::nonfinite::option")]
    pub abs_s_c0_nm: Option<f64>,
    /// Bound (12) on the hitting time with the corrected denominator
    /// α − (n B_A B_W2 B_W1 B_Ẋ + B_τ̇); null when (11) fails and the bound says nothing.
    #[serde(default, with = "crate::nonfinite::option")]
    pub hitting_time_bound_12_s: Option<f64>,
    /// The measured hitting time (s).
    #[serde(default, with = "crate::nonfinite::option")]
    pub hitting_time_measured_s: Option<f64>,
    /// Condition (11) with the design bounds of the projection (`nn.robust.projection_b_w1`,
    /// `projection_b_w2`), when it is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignCheck>,
}

/// The hitting times of s_c per joint, measured and bound (12), one line per joint as
/// `smfel run` prints them.
#[derive(Debug, Clone, Copy)]
pub struct HittingTimes<'a>(pub &'a [TheoremCheck]);

impl std::fmt::Display for HittingTimes<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let fmt = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.4} s"));
        for (j, t) in self.0.iter().enumerate() {
            writeln!(
                f,
                "joint {}: hitting time of s_c measured {}, bound (12) {}",
                j + 1,
                fmt(t.hitting_time_measured_s),
                fmt(t.hitting_time_bound_12_s)
            )?;
        }
        Ok(())
    }
}

/// Condition (11) when the projection makes B_W1 and B_W2 design constants.
///
/// Before the run, with B_A of the activation, (11) reads α > K B_Ẋ + B_τ̇ with the known
/// K = n B_A B_W1 B_W2 (`weight_factor`); B_Ẋ and B_τ̇ are signals of the closed loop, so the
/// smallest α (11) asks for (`alpha_required`) takes them as measured along the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignCheck {
    /// B_W1 of the design (row norm of W1).
    #[serde(with = "crate::nonfinite::number")]
    pub b_w1: f64,
    /// B_W2 of the design (hidden |w2_i|, N m).
    #[serde(with = "crate::nonfinite::number")]
    pub b_w2: f64,
    /// B_A of the activation.
    #[serde(with = "crate::nonfinite::number")]
    pub b_a: f64,
    /// K = n B_A B_W1 B_W2, known before the run.
    #[serde(with = "crate::nonfinite::number")]
    pub weight_factor: f64,
    /// The smallest α of (11) with the design bounds and the measured B_Ẋ, B_τ̇:
    /// K B_Ẋ + B_τ̇ (N m/s).
    #[serde(with = "crate::nonfinite::number")]
    pub alpha_required: f64,
    /// The α it is held against (N m/s): `nn.alpha`, or α_min when α adapts.
    #[serde(with = "crate::nonfinite::number")]
    pub alpha: f64,
    /// Whether α > `alpha_required`, i.e. (11) holds with the design bounds.
    pub holds: bool,
    /// Whether the measured B_W1, B_W2 stayed within the design's (they must, by the
    /// projection; up to one rounding of the rescaling).
    pub measured_within_design: bool,
}

impl TheoremCheck {
    /// Builds the check from the measured bounds and the joint's metrics.
    pub fn new(bounds: TheoremBounds, n_hidden: usize, alpha: f64, metrics: &JointMetrics) -> Self {
        let rhs = n_hidden as f64 * bounds.b_a * bounds.b_w1 * bounds.b_xdot * bounds.b_w2
            + bounds.b_taudot;
        let holds = alpha > rhs;
        let s0 = metrics.s_c_at_reaching_start_nm.map(f64::abs);
        TheoremCheck {
            bounds,
            n_hidden,
            alpha,
            condition_11_rhs: rhs,
            condition_11_holds: holds,
            abs_s_c0_nm: s0,
            hitting_time_bound_12_s: if holds {
                s0.map(|s| s / (alpha - rhs))
            } else {
                None
            },
            hitting_time_measured_s: metrics.hitting_time_s,
            design: None,
        }
    }

    /// The same check with condition (11) also evaluated with the design bounds (B_W1, B_W2)
    /// of a projection, B_A of the activation, against `alpha` (the smallest α of the run).
    pub fn with_design(mut self, design: (f64, f64), b_a: f64, alpha: f64) -> Self {
        let (b_w1, b_w2) = design;
        let k = self.n_hidden as f64 * b_a * b_w1 * b_w2;
        let required = k * self.bounds.b_xdot + self.bounds.b_taudot;
        let slack = 1.0 + 1e-12;
        self.design = Some(DesignCheck {
            b_w1,
            b_w2,
            b_a,
            weight_factor: k,
            alpha_required: required,
            alpha,
            holds: alpha > required,
            measured_within_design: self.bounds.b_w1 <= b_w1 * slack
                && self.bounds.b_w2 <= b_w2 * slack,
        });
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theorem_condition_and_corrected_bound() {
        let bounds = TheoremBounds {
            b_x: 1.0,
            b_xdot: 2.0,
            b_w1: 3.0,
            b_w2: 0.5,
            b_a: 1.0,
            b_taudot: 10.0,
        };
        let m = JointMetrics {
            s_c_at_reaching_start_nm: Some(-6.0),
            hitting_time_s: Some(0.01),
            ..JointMetrics::default()
        };
        // rhs = 5 · 1 · 3 · 2 · 0.5 + 10 = 25.
        let held = TheoremCheck::new(bounds, 5, 40.0, &m);
        assert_eq!(held.condition_11_rhs, 25.0);
        assert!(held.condition_11_holds);
        assert_eq!(held.hitting_time_bound_12_s, Some(6.0 / 15.0));
        let failed = TheoremCheck::new(bounds, 5, 20.0, &m);
        assert!(!failed.condition_11_holds);
        assert_eq!(failed.hitting_time_bound_12_s, None);
        // Design bounds B_W1 = 4, B_W2 = 0.25: K = 5 · 1 · 4 · 0.25 = 5, α ≥ 5 · 2 + 10 = 20.
        let d = failed
            .clone()
            .with_design((4.0, 0.25), 1.0, 20.0)
            .design
            .unwrap();
        assert_eq!((d.weight_factor, d.alpha_required), (5.0, 20.0));
        assert!(!d.holds, "α must exceed it");
        assert!(!d.measured_within_design, "B_W2 = 0.5 was measured");
        let d = held.with_design((3.0, 0.5), 1.0, 40.0).design.unwrap();
        assert!(d.holds && d.measured_within_design);
        assert_eq!(d.alpha_required, 25.0);
    }
}
