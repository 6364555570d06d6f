//! `[nn.robust]`: the robust variants of law (10) ([`crate::control::fel::robust`]). The table
//! is optional and every key in it too; absent (the default) is the paper's law. The keys are
//! the same for every joint.

use serde::{Deserialize, Serialize};

use super::value::{check_range, Range};
use super::{show, ConfigError};
use crate::control::fel::law::SlidingMode;
use crate::control::fel::robust::{AdaptiveAlpha, Projection, Robust, SigmaMod};

/// `[nn.robust]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustConfig {
    /// Dead zone d0 on |τc| (N m): no learning while |τc| ≤ d0. 0 (default) = off.
    #[serde(default)]
    pub dead_zone_nm: f64,
    /// e-modification κ (1/(N m s)): leakage −κ |τc| W. 0 (default) = off.
    #[serde(default)]
    pub e_mod_kappa: f64,
    /// Switching σ-modification σ0 (1/s); on when > 0, then needs `sigma_w1_radius` and
    /// `sigma_w2_radius`. 0 (default) = off.
    #[serde(default)]
    pub sigma: f64,
    /// M0 of W1 for the σ-modification (‖W1‖_F).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_w1_radius: Option<f64>,
    /// M0 of the hidden w2 for the σ-modification (N m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_w2_radius: Option<f64>,
    /// Projection: B_W1, the radius of every row of W1. Given together with
    /// `projection_b_w2`; absent (default) = no projection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_b_w1: Option<f64>,
    /// Projection: B_W2, the bound on every hidden |w2_i| (N m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_b_w2: Option<f64>,
    /// Let the e- and σ-modification leak the output bias w2_(n+1) too (default false: the
    /// bias is not leaked; the projection never clamps it).
    #[serde(default)]
    pub leak_bias: bool,
    /// Adaptive α: γ of α̇ = γ|τc| − γνα; on when given (with `alpha_nu`, `alpha_min`,
    /// `alpha_max`; `nn.alpha` is the initial α and must lie within the limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_gamma: Option<f64>,
    /// Adaptive α: ν (N m per N m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_nu: Option<f64>,
    /// Adaptive α: α_min (N m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_min: Option<f64>,
    /// Adaptive α: α_max (N m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_max: Option<f64>,
    /// With `sigma_w2_radius` or `projection_b_w2` given as `"auto"`: the band [low, high] of
    /// a joint's peak ideal torque max |τ*_j| (N m) in which its output layer keeps the base
    /// numbers; below it the layer is scaled by max |τ*_j| / low, above by max |τ*_j| / high
    /// (absent: [1, 80], [`crate::config::design::TORQUE_LOW_NM`] and `TORQUE_HIGH_NM`;
    /// `[T, T]` scales every joint by max |τ*_j| / T).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto_output_band_nm: Option<[f64; 2]>,
}

/// The largest radius or gain a key takes (beyond it the products in the law overflow long
/// before they could matter).
const MAX: f64 = 1e12;

impl RobustConfig {
    /// Range checks, naming the key (`nn.robust.…`), against the initial α of each joint.
    pub fn check(&self, origin: &str, alphas: &[f64]) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| {
            Err(ConfigError::Key {
                origin: origin.to_string(),
                key: format!("nn.robust.{key}"),
                message,
            })
        };
        let range = |key: &str, v: f64, positive: bool| {
            let range = if positive {
                Range::Positive
            } else {
                Range::NonNegative
            };
            check_range(origin, &format!("nn.robust.{key}"), v, range, Some(MAX))
        };
        let together = |keys: &[(&str, Option<f64>)]| {
            let given: Vec<&str> = keys.iter().filter(|k| k.1.is_some()).map(|k| k.0).collect();
            if !given.is_empty() && given.len() < keys.len() {
                let missing = keys.iter().find(|k| k.1.is_none()).map_or("", |k| k.0);
                return bad(
                    missing,
                    format!("not given, but {} is: give all of them or none", given[0]),
                );
            }
            Ok(())
        };
        range("dead_zone_nm", self.dead_zone_nm, false)?;
        range("e_mod_kappa", self.e_mod_kappa, false)?;
        range("sigma", self.sigma, false)?;
        if let Some(r) = self.sigma_w1_radius {
            range("sigma_w1_radius", r, true)?;
        }
        if let Some(r) = self.sigma_w2_radius {
            range("sigma_w2_radius", r, true)?;
        }
        if self.sigma > 0.0 {
            for (key, v) in [
                ("sigma_w1_radius", self.sigma_w1_radius),
                ("sigma_w2_radius", self.sigma_w2_radius),
            ] {
                if v.is_none() {
                    return bad(key, "not given, but nn.robust.sigma > 0 needs it".into());
                }
            }
        }
        together(&[
            ("projection_b_w1", self.projection_b_w1),
            ("projection_b_w2", self.projection_b_w2),
        ])?;
        if let Some([low, high]) = self.auto_output_band_nm {
            range("auto_output_band_nm", low, true)?;
            range("auto_output_band_nm", high, true)?;
            if low > high {
                return bad(
                    "auto_output_band_nm",
                    format!("its low end {low} must be <= its high end {high}"),
                );
            }
        }
        if let Some(v) = self.projection_b_w1 {
            range("projection_b_w1", v, true)?;
        }
        if let Some(v) = self.projection_b_w2 {
            range("projection_b_w2", v, true)?;
        }
        together(&[
            ("alpha_gamma", self.alpha_gamma),
            ("alpha_nu", self.alpha_nu),
            ("alpha_min", self.alpha_min),
            ("alpha_max", self.alpha_max),
        ])?;
        if let (Some(g), Some(nu), Some(lo), Some(hi)) = (
            self.alpha_gamma,
            self.alpha_nu,
            self.alpha_min,
            self.alpha_max,
        ) {
            range("alpha_gamma", g, false)?;
            range("alpha_nu", nu, false)?;
            range("alpha_min", lo, false)?;
            range("alpha_max", hi, true)?;
            if lo > hi {
                return bad(
                    "alpha_min",
                    format!(
                        "must be <= nn.robust.alpha_max = {}, got {}",
                        show(hi),
                        show(lo)
                    ),
                );
            }
            for (j, a) in alphas.iter().enumerate() {
                if !(lo..=hi).contains(a) {
                    return bad(
                        "alpha_min",
                        format!(
                            "the initial alpha nn.alpha = {} (joint {}) must lie within \
                             [alpha_min, alpha_max] = [{}, {}]",
                            show(*a),
                            j + 1,
                            show(lo),
                            show(hi)
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The learning law of one joint: law (10) with α, δ and the terms this table turns on.
    pub fn law(&self, law: SlidingMode) -> Robust {
        let sigma = match (self.sigma_w1_radius, self.sigma_w2_radius) {
            (Some(w1), Some(w2)) if self.sigma > 0.0 => Some(SigmaMod {
                sigma: self.sigma,
                w1_radius: w1,
                w2_radius: w2,
            }),
            _ => None,
        };
        let projection = match (self.projection_b_w1, self.projection_b_w2) {
            (Some(b_w1), Some(b_w2)) => Some(Projection { b_w1, b_w2 }),
            _ => None,
        };
        let adaptive = match (
            self.alpha_gamma,
            self.alpha_nu,
            self.alpha_min,
            self.alpha_max,
        ) {
            (Some(gamma), Some(nu), Some(alpha_min), Some(alpha_max)) => Some(AdaptiveAlpha {
                gamma,
                nu,
                alpha_min,
                alpha_max,
            }),
            _ => None,
        };
        Robust {
            law,
            dead_zone_nm: self.dead_zone_nm,
            e_mod_kappa: self.e_mod_kappa,
            sigma,
            projection,
            adaptive,
            leak_bias: self.leak_bias,
        }
    }

    /// The design bounds (B_W1, B_W2) the projection enforces, if it is on.
    pub fn design_bounds(&self) -> Option<(f64, f64)> {
        self.projection_b_w1.zip(self.projection_b_w2)
    }
}
