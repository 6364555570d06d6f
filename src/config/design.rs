//! `"auto"`: the design numbers of a run derived from the arm and its reference.
//!
//! The keys `pd.kp`, `pd.kd`, `nn.alpha`, `nn.delta` (per joint, the whole key), `nn.hidden`,
//! `nn.robust.sigma_w1_radius`, `sigma_w2_radius`, `projection_b_w1` and `projection_b_w2`
//! accept the string `"auto"` (and `nn.input_scale` is `"auto"` by default). [`Config::load_for_model`] then derives them, deterministically,
//! from the analytic chain model of the MJCF (M(q) and G(q), armature and joint damping
//! included) along the reference (`[trajectory]`) and its ideal torque τ* = M(q_des) q̈_des +
//! C(q_des, q̇_des) q̇_des + G(q_des) − τ_passive(q̇_des) ([`crate::log::ideal`]). The rule:
//!
//! * **Sampling.** The reference over its first [`HORIZON_S`] = 30 s (not `sim.duration_s`, so a
//!   short and a long run get the same design), τ* every [`SAMPLE_S`] = 1 ms, M(q_des) and
//!   G(q_des) every [`MASS_SAMPLE_S`] = 10 ms. Per joint: M_jj,max = max M_jj, G_max = max |G_j|,
//!   max |τ*_j|, RMS τ*_j, and the torque rate ρ_j = max |τ*_j(t) − τ*_j(t − 10 ms)| / 10 ms
//!   over t ≥ 1 s (the presets' "rate over 10 ms windows after 1 s"), with its RMS beside it.
//! * **PD gains (2)**, the presets' rule: natural frequency ωn = [`OMEGA_N`] = 10 rad/s and
//!   damping ratio ζ = [`ZETA`] = 0.5 on M_jj,max, kP = M_jj,max ωn², raised to
//!   G_max / [`SAG_RAD`] (0.13 rad) when gravity alone would pull the joint further off under PD,
//!   and kD = 2 ζ √(kP M_jj,max) (= 2 ζ ωn M_jj,max when kP is not raised). The paper arm's
//!   1000 / 100 is this rule on its M11 of 10.5 kg m².
//! * **Network size**: `nn.hidden = "auto"` is [`HIDDEN`] = 200, the wide network with which
//!   the paper's α works on its arm and σ-modification keeps the weights bounded over 600 s
//!   (configs/robust.toml); with 5 neurons the output bias and a few saturated neurons carry the
//!   torque and no variant tried kept the norms still.
//! * **α of law (10)**: identity (15) says one control step moves τn by
//!   α dt (1 + Σ_i A_i w2_i²). The bracket is estimated at the initial weights, w2_i and the
//!   bias weights of W1 uniform in ±r (`nn.init_range`), inputs e, ė ≈ 0:
//!   β = 1 + n (r²/3) E_{u∈U(−r,r)}[f'(u)] (51.8 for 200 tanh neurons in ±1, against the
//!   32–53 that scripts/effective_gain.sh measures). α is set so that the effective gain
//!   α β is [`KAPPA`] = 5 times the torque rate the reference needs: α_j = κ ρ_j / β. Why 5:
//!   κ > 1 lets τn outrun the rate the arm needs (with margin for β, which varies over the
//!   run), and once the law switches sign every step, Δτ ≈ α β dt = κ ρ_j dt against the
//!   ideal torque's std(Δτ*) ≈ ρ_j dt / √2 for a sinusoidal τ*, so std(Δτ)/std(Δτ*) ≈ √2 κ
//!   at most: κ = 10 (α = the presets' α / 10) read 10–16 on the heavy joints over 120 s,
//!   κ = 5 read 3.1–7.1 on the three-link arm and the PUMA with the thin δ of before
//!   2026-12-18 and reads 1.0–4.3 with the half-step δ below (a τ* whose largest rate is more
//!   than √2 × its RMS rate can exceed the estimate: the user arm's elbow, 3.3 ×, read 13.8
//!   with the thin δ). With the wide network,
//!   α_j ≈ 0.097 ρ_j, the presets' α (2 ρ_j) / 20.
//! * **δ of (23)**: δ_j = [`DELTA_STEPS`] (½) × the law's full step α_j β_j dt = ½ κ ρ_j dt
//!   (dt = `sim.dt_s`). Law (23) moves the weights by α s/(|s| + δ): for |s_c| ≫ δ a step of
//!   full size α β dt whatever |s_c|, for |s_c| ≪ δ a step proportional to s_c. Near the
//!   sliding surface the sign law overshoots by up to one full step and switches sign, so τc
//!   rings at about a step's size; a δ much smaller than a step never takes the proportional
//!   branch there. The rule before 2026-12-18, δ_j = ρ_j / 3000 s (the presets' α / 6000 s),
//!   was a fifteenth of a full step at dt = 1 ms and a thirtieth at 2 ms, so the law was the
//!   sign law: the user arm's elbow chattered, std(Δτ) = 13.8 × std(Δτ*) over 120 s, and three
//!   joints of the two arms of tests/models missed (τc 11.7 % and 10.6 %, Δτ 10.3 ×). Half a
//!   step removes all four misses, cuts std(Δτ) to 0.16–0.67 × the thin layer's on every joint
//!   of scripts/any_arm.sh's arms (its `*_thin_delta` runs are the ablation), and raises RMS e
//!   on most, at most to 1.38 mrad; one full step, the other value tried (not stored), tracked
//!   worse on the heaviest joints.
//!   `tau_star_rate_rms_nm_s` records the RMS rate beside the peak ρ_j: std(Δτ*) ≈ that × dt.
//! * **The output layer, per joint** (when `nn.robust.sigma_w2_radius` or
//!   `nn.robust.projection_b_w2` is `"auto"`). The σ radius 7 N m ([`SIGMA_W2_RADIUS`]), the
//!   projection bound 2 N m ([`PROJECTION_B_W2`]) and the initial w2 in ±r are sized for the
//!   200-neuron network in ±1, not for the arm: its initial output (several N m) swamps a
//!   joint whose τ* peaks below 1 N m, and ‖w2‖ ≲ 7 caps the output near the 80 N m of the
//!   paper arm's shoulder. These numbers meet the five long-run properties on every shipped
//!   joint, whose peaks max |τ*_j| span 1.1 N m (PUMA wrist) to 80 N m (paper arm shoulder),
//!   so the rule keeps them there and scales only outside: s_j = max |τ*_j| / [`TORQUE_LOW_NM`]
//!   (1 N m) below it, max |τ*_j| / [`TORQUE_HIGH_NM`] (80 N m) above it, 1 between (never
//!   below [`OUTPUT_SCALE_FLOOR`]). Joint j's initial w2 (bias included) is drawn in ±r and
//!   multiplied by s_j, its σ radius is 7 s_j and its projection bound 2 s_j (each for the key
//!   given as `"auto"`; the radius of W1 and B_W1 are about the hidden layer, which sees the
//!   same inputs on every arm: see the next item). The network's output is linear in w2, so the whole
//!   output layer, its initial error and its ceiling scale with the torque the joint needs.
//!   Identity (15) then has the bracket β_j = 1 + s_j² (β − 1) (every w2_i² scales by s_j²),
//!   and α_j = κ ρ_j / β_j keeps the effective gain α_j β_j = κ ρ_j. Condition (11)'s design
//!   check (`theorem[j].design`) reads joint j's own B_W2 = 2 N m × s_j.
//! * **The hidden layer** (when `nn.robust.sigma_w1_radius` or `projection_b_w1` is `"auto"`,
//!   [`hidden_layer`]): its inputs are the joint's e and ė (or whatever `nn.inputs` lists), the
//!   same kind of signal on every arm, so nothing of the arm enters. What enters is the
//!   network: the σ radius is [`SIGMA_W1_RADIUS`] (12) × the expected initial ‖W1‖_F,
//!   √(n (m + 1) r²/3) for n neurons, m input signals and weights in ±r, over that of the
//!   200-neuron two-input network in ±1 (14.1), i.e. 0.85 × the initial norm, just below it
//!   as configs/robust.toml chose; the projection bound B_W1 is [`PROJECTION_B_W1`] (4) × the
//!   expected initial row norm √((m + 1) r²/3). Both are exactly 12 and 4 for that network.
//! * **The output layer under the PD's damping.** The initial network is a random static map
//!   of its inputs, and τ = τc − τn puts its slopes beside the PD's gains: the effective kD is
//!   kD − ∂τn/∂ė, and kP − ∂τn/∂e. At the initial weights these slopes have zero mean and an
//!   RMS of g s_j over the seeds, g = √(n (r²/3)² E[f'(u)²]) (u uniform in ±r;
//!   [`input_gain`]: 3.70 N m s/rad for 200 tanh neurons in ±1). On a light joint the PD rule's
//!   kD is small (0.05–2 N m s/rad on the shipped and generated arms' wrists) and a
//!   network at s_j = 1 can undo it: the joint starts unstable and tracks tens to hundreds of
//!   mrad off until the law has reshaped the network (light_four_link, 64–134 mrad RMS over 20 s
//!   and divergent at 120 s). So s_j is capped at [`PD_SHARE`] min(kP_j, kD_j) / g: the
//!   slopes' RMS is at most half the PD's gains, and the chance that the initial network
//!   cancels a joint's damping is that of a normal deviate beyond 2σ (2.3 %). The kP and kD
//!   are the run's (derived or given). The cap binds only where kD_j < 2 g (7.4 N m s/rad); the
//!   paper arm's joints (kD 105 and 20) keep s_j = 1.
//! * A joint whose reference needs almost no torque change (ρ_j below max |τ*_j| / 10 s, e.g. a
//!   joint held still against gravity) uses ρ_j = max |τ*_j| / [`SETTLE_S`], and never less than
//!   [`RATE_FLOOR`], so that α and δ stay positive.
//!
//! Every derived number and the quantities it came from are in [`Design`], which the run
//! writes into `summary.json` (`design`) and `smfel config` prints.

use std::path::Path;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::{Config, ConfigError, Joints, PerJoint};
use crate::control::fel::network::Activation;
use crate::dynamics::{Chain, Dynamics};
use crate::log::ideal::IdealTorque;
use crate::trajectory::Reference;

/// The design keys that accept `"auto"`, as (table, key).
pub const AUTO_KEYS: &[(&str, &str)] = &[
    ("pd", "kp"),
    ("pd", "kd"),
    ("nn", "alpha"),
    ("nn", "delta"),
    ("nn", "hidden"),
    ("nn.robust", "sigma_w1_radius"),
    ("nn.robust", "sigma_w2_radius"),
    ("nn.robust", "projection_b_w1"),
    ("nn.robust", "projection_b_w2"),
];
/// The reference is sampled over its first 30 s (s).
pub const HORIZON_S: f64 = 30.0;
/// τ* is sampled every 1 ms (s).
pub const SAMPLE_S: f64 = 1e-3;
/// M(q) and G(q) are sampled every 10 ms (s).
pub const MASS_SAMPLE_S: f64 = 1e-2;
/// The window of the torque rate (s).
pub const RATE_WINDOW_S: f64 = 1e-2;
/// The rate is taken from this time on (s), after the start from rest.
pub const RATE_FROM_S: f64 = 1.0;
/// Natural frequency of the PD rule (rad/s).
pub const OMEGA_N: f64 = 10.0;
/// Damping ratio of the PD rule.
pub const ZETA: f64 = 0.5;
/// The largest offset gravity may cause under PD alone (rad): the paper arm's 127 N m / 1000.
pub const SAG_RAD: f64 = 0.13;
/// `nn.hidden = "auto"`.
pub const HIDDEN: usize = 200;
/// The effective gain α β of identity (15) over the torque rate the reference needs.
pub const KAPPA: f64 = 5.0;
/// δ_j = this × the law's full step α_j β_j dt = this × κ ρ_j dt (see the module docs).
pub const DELTA_STEPS: f64 = 0.5;
/// The slowest learning the rule allows: ρ_j ≥ max |τ*_j| / this (s).
pub const SETTLE_S: f64 = 10.0;
/// The smallest torque rate used (N m/s).
pub const RATE_FLOOR: f64 = 1e-3;
/// `nn.robust.sigma_w2_radius = "auto"` at output scale 1: M0 of the hidden w2 of the
/// 200-neuron network in ±1 (configs/robust.toml; its initial ‖w2‖ is about 8) (N m).
pub const SIGMA_W2_RADIUS: f64 = 7.0;
/// `nn.robust.sigma_w1_radius = "auto"` for the 200-neuron network of two inputs in ±1
/// (configs/robust.toml): 0.85 × its expected initial ‖W1‖_F, √(200 · 3 / 3) = 14.1; another
/// network gets this × its own expected initial norm over 14.1 ([`hidden_layer`]).
pub const SIGMA_W1_RADIUS: f64 = 12.0;
/// `nn.robust.projection_b_w1 = "auto"` for a network of two inputs in ±1 (configs/robust.toml):
/// 4 × the expected initial norm of a row of W1, √(3 / 3) = 1 ([`hidden_layer`]).
pub const PROJECTION_B_W1: f64 = 4.0;
/// `nn.robust.projection_b_w2 = "auto"` at output scale 1 (configs/robust.toml) (N m).
pub const PROJECTION_B_W2: f64 = 2.0;
/// The smallest peak torque max |τ*_j| the output layer at scale 1 suits (N m): the PUMA
/// wrist's 1.1 N m, the lightest shipped joint that meets the five properties at scale 1.
pub const TORQUE_LOW_NM: f64 = 1.0;
/// The largest peak torque the output layer at scale 1 suits (N m): the paper arm's shoulder,
/// 80 N m, the heaviest shipped joint that meets the five properties at scale 1.
pub const TORQUE_HIGH_NM: f64 = 80.0;
/// The smallest output scale (a joint that needs no torque keeps a learning output layer).
pub const OUTPUT_SCALE_FLOOR: f64 = 1e-3;
/// The initial network's RMS slope from e and ė, at most this share of the PD's kP and kD:
/// s_j ≤ this × min(kP_j, kD_j) / [`input_gain`] (see the module docs).
pub const PD_SHARE: f64 = 0.5;

/// What `"auto"` derived for a run: `summary.json`'s `design`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Design {
    /// The keys given as `"auto"` (`pd.kp`, …): those whose derived values the run uses.
    pub auto: Vec<String>,
    /// `nn.hidden` the run uses (derived when `nn.hidden` is in `auto`).
    pub hidden: usize,
    /// β = 1 + n (r²/3) E[f'(u)], u uniform in ±r: the bracket of identity (15) at the initial
    /// weights.
    pub network_factor: f64,
    /// g = √(n (r²/3)² E[f'(u)²]): the RMS slope ∂τn/∂x of the initial network at output
    /// scale 1 from one input x (e or ė; N m per unit of the input), which the output scale
    /// keeps at most [`PD_SHARE`] of the PD's gains.
    #[serde(default)]
    pub input_gain: f64,
    /// `nn.robust.sigma_w1_radius` derived for the hidden layer, when that key is `"auto"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_w1_radius: Option<f64>,
    /// `nn.robust.projection_b_w1` derived for the hidden layer, when that key is `"auto"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_b_w1: Option<f64>,
    /// The rule's constants (ωn, ζ, sag, κ, δ time, horizon, windows), for the record.
    pub rule: Rule,
    /// Per joint, joint 1 first: the derived numbers and what they came from.
    pub joints: Vec<JointDesign>,
}

/// The constants of the rule (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Rule {
    /// ωn of the PD rule (rad/s).
    pub omega_n_rad_s: f64,
    /// ζ of the PD rule.
    pub zeta: f64,
    /// The gravity offset bound (rad).
    pub sag_rad: f64,
    /// κ: effective gain over torque rate.
    pub kappa: f64,
    /// δ_j / ρ_j (s): [`DELTA_STEPS`] × κ × `sim.dt_s`.
    pub delta_s: f64,
    /// δ_j over the law's full step α_j β_j dt ([`DELTA_STEPS`]; absent in summaries written
    /// before 2026-12-18, whose δ_j was ρ_j / 3000 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_steps: Option<f64>,
    /// The sampled length of the reference (s).
    pub horizon_s: f64,
    /// The slowest learning allowed, ρ_j ≥ max |τ*_j| / this (s).
    pub settle_s: f64,
    /// The window of the torque rate (s).
    pub rate_window_s: f64,
    /// The band of max |τ*_j| in which the output layer is not scaled (N m), when it is
    /// scaled (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_band_nm: Option<[f64; 2]>,
    /// [`PD_SHARE`], when the output layer is scaled (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pd_share: Option<f64>,
}

/// One joint's derived numbers and the quantities they came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct JointDesign {
    /// The joint's name in the MJCF.
    pub joint: String,
    /// max M_jj along the reference (kg m²).
    pub m_jj_max: f64,
    /// max |G_j| along the reference (N m).
    pub g_max_nm: f64,
    /// max |τ*_j| (N m).
    pub tau_star_max_nm: f64,
    /// RMS τ*_j (N m).
    pub tau_star_rms_nm: f64,
    /// max |dτ*_j/dt| over 10 ms windows after 1 s (N m/s).
    pub tau_star_rate_nm_s: f64,
    /// RMS dτ*_j/dt over the same windows (N m/s).
    #[serde(default)]
    pub tau_star_rate_rms_nm_s: f64,
    /// ρ_j, the rate the rule uses (N m/s): the rate, at least max |τ*_j| / 10 s.
    pub rate_used_nm_s: f64,
    /// Derived kP (N m/rad).
    pub kp: f64,
    /// Derived kD (N m s/rad).
    pub kd: f64,
    /// Derived α (N m/s).
    pub alpha: f64,
    /// Derived δ (N m).
    pub delta: f64,
    /// The output layer's scale s_j (1 unless `nn.robust.sigma_w2_radius` or
    /// `projection_b_w2` is `"auto"`): max |τ*_j| / 1 N m below 1 N m, max |τ*_j| / 80 N m
    /// above 80 N m, 1 between; at most [`PD_SHARE`] min(kP_j, kD_j) / g
    /// ([`JointDesign::output_scale_cap`]).
    #[serde(default)]
    pub output_scale: f64,
    /// The cap of the output scale by the PD's gains, [`PD_SHARE`] min(kP_j, kD_j) / g: the
    /// output scale is the band's scale or this, the smaller (0 when the output layer is not
    /// scaled).
    #[serde(default)]
    pub output_scale_cap: f64,
    /// β_j = 1 + s_j² (β − 1): the bracket of identity (15) with this joint's output layer.
    #[serde(default)]
    pub network_factor: f64,
    /// M0 of the hidden w2 this joint uses when `nn.robust.sigma_w2_radius = "auto"`:
    /// 7 N m × s_j (N m).
    #[serde(default)]
    pub sigma_w2_radius: f64,
    /// B_W2 this joint uses when `nn.robust.projection_b_w2 = "auto"`: 2 N m × s_j (N m).
    #[serde(default)]
    pub projection_b_w2: f64,
}

/// Replaces every design key of `table` whose value is the string `"auto"` by a placeholder
/// number (to be overwritten by [`Config::resolve_design`]) and returns those keys.
pub(crate) fn take_auto(table: &mut toml::Table) -> Vec<String> {
    let mut auto = Vec::new();
    for &(t, k) in AUTO_KEYS {
        let Some(sub) = sub_table(table, t) else {
            continue;
        };
        if sub.get(k).and_then(|v| v.as_str()) == Some("auto") {
            let placeholder = match k {
                "hidden" => toml::Value::Integer(HIDDEN as i64),
                "sigma_w1_radius" => toml::Value::Float(SIGMA_W1_RADIUS),
                "projection_b_w1" => toml::Value::Float(PROJECTION_B_W1),
                "sigma_w2_radius" => toml::Value::Float(SIGMA_W2_RADIUS),
                "projection_b_w2" => toml::Value::Float(PROJECTION_B_W2),
                _ => toml::Value::Float(1.0),
            };
            sub.insert(k.to_string(), placeholder);
            auto.push(format!("{t}.{k}"));
        }
    }
    auto
}

/// The table at a dotted `path` (`nn.robust`) of `table`, if there is one.
fn sub_table<'a>(table: &'a mut toml::Table, path: &str) -> Option<&'a mut toml::Table> {
    let mut sub = table;
    for p in path.split('.') {
        sub = sub.get_mut(p)?.as_table_mut()?;
    }
    Some(sub)
}

/// The output layer's scale s_j for a joint whose peak ideal torque is `tau_max` (N m): 1 for
/// peaks within `[low, high]` (by default [`TORQUE_LOW_NM`], [`TORQUE_HIGH_NM`];
/// `nn.robust.auto_output_band_nm`), else the peak over the nearer end.
pub fn output_scale(tau_max: f64, [low, high]: [f64; 2]) -> f64 {
    if tau_max < low {
        (tau_max / low).max(OUTPUT_SCALE_FLOOR)
    } else if tau_max > high {
        tau_max / high
    } else {
        1.0
    }
}

/// Whether the design scales the output layer per joint: when `nn.robust.sigma_w2_radius` or
/// `nn.robust.projection_b_w2` is `"auto"`.
pub fn scales_output(auto: &[String]) -> bool {
    auto.iter()
        .any(|k| k == "nn.robust.sigma_w2_radius" || k == "nn.robust.projection_b_w2")
}

/// The hidden layer's σ radius and projection bound for a network of `hidden` neurons, `inputs`
/// input signals (the bias column adds one) and initial weights uniform in ±`init_range`:
/// [`SIGMA_W1_RADIUS`] × √(n (m + 1) r² / 3) / √200 and [`PROJECTION_B_W1`] × √((m + 1) r² / 3),
/// the expected initial ‖W1‖_F and row norm scaled as configs/robust.toml's 12 and 4 are for
/// its network (n = 200, m = 2, r = 1, where this gives them exactly).
pub fn hidden_layer(hidden: usize, inputs: usize, init_range: f64) -> (f64, f64) {
    let cols = (inputs + 1) as f64;
    let r2 = init_range * init_range;
    (
        SIGMA_W1_RADIUS * (hidden as f64 * cols * r2 / 3.0).sqrt() / 200f64.sqrt(),
        PROJECTION_B_W1 * (cols * r2 / 3.0).sqrt(),
    )
}

/// β = 1 + n (r²/3) E[f'(u)], u uniform in ±r (midpoint rule, 1000 points; f'(0) at r = 0).
pub fn network_factor(hidden: usize, init_range: f64, activation: Activation) -> f64 {
    let r = init_range;
    let mean_slope = if r > 0.0 {
        const N: usize = 1000;
        (0..N)
            .map(|i| {
                activation
                    .eval(-r + (i as f64 + 0.5) * 2.0 * r / N as f64)
                    .1
            })
            .sum::<f64>()
            / N as f64
    } else {
        activation.eval(0.0).1
    };
    1.0 + hidden as f64 * r * r / 3.0 * mean_slope
}

/// g = √(n (r²/3)² E[f'(u)²]), u uniform in ±r (midpoint rule, 1000 points; 0 at r = 0): the
/// RMS, over the initial weights (W1 and w2 uniform in ±r), of the slope ∂τn/∂x at x = 0 of a
/// network of `hidden` neurons from one of its inputs, Σ_i w2_i f'(b_i) W1_ix. Each term has
/// zero mean and variance (r²/3)² E[f'(b)²], and the terms are independent.
pub fn input_gain(hidden: usize, init_range: f64, activation: Activation) -> f64 {
    let r = init_range;
    if r <= 0.0 {
        return 0.0;
    }
    const N: usize = 1000;
    let mean_sq_slope = (0..N)
        .map(|i| {
            activation
                .eval(-r + (i as f64 + 0.5) * 2.0 * r / N as f64)
                .1
                .powi(2)
        })
        .sum::<f64>()
        / N as f64;
    (hidden as f64 * (r * r / 3.0).powi(2) * mean_sq_slope).sqrt()
}

/// The arm and reference quantities of one joint (see the module docs).
#[derive(Debug, Clone, Copy, Default)]
struct Along {
    m_jj_max: f64,
    g_max: f64,
    tau_max: f64,
    tau_sq: f64,
    rate: f64,
    rate_sq: f64,
    rate_n: usize,
}

/// Samples the reference on the chain model.
fn along(chain: Chain, reference: &dyn Reference) -> Vec<Along> {
    let n = chain.dof();
    let mut ideal = IdealTorque::new(chain.clone());
    let mut chain = chain;
    let mut out = vec![Along::default(); n];
    let steps = (HORIZON_S / SAMPLE_S).round() as usize;
    let lag = (RATE_WINDOW_S / SAMPLE_S).round() as usize;
    let every = (MASS_SAMPLE_S / SAMPLE_S).round() as usize;
    let from = (RATE_FROM_S / SAMPLE_S).round() as usize;
    let mut history = vec![vec![0.0; n]; lag + 1];
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut m = DMatrix::zeros(n, n);
    let zero = vec![0.0; n];
    let mut g = vec![0.0; n];
    for k in 0..=steps {
        let t = k as f64 * SAMPLE_S;
        let tau = ideal.at(reference, t);
        let slot = k % (lag + 1);
        history[slot].copy_from_slice(tau);
        if k % every == 0 {
            reference.sample(t, &mut q, &mut dq, &mut ddq);
            chain.mass_matrix(&q, &mut m);
            chain.bias(&q, &zero, &mut g);
        }
        for (j, a) in out.iter_mut().enumerate() {
            let tj = history[slot][j];
            a.tau_max = a.tau_max.max(tj.abs());
            a.tau_sq += tj * tj;
            if k % every == 0 {
                a.m_jj_max = a.m_jj_max.max(m[(j, j)]);
                a.g_max = a.g_max.max(g[j].abs());
            }
            if k >= from && k >= lag {
                let before = history[(k - lag) % (lag + 1)][j];
                let r = (tj - before) / RATE_WINDOW_S;
                a.rate = a.rate.max(r.abs());
                a.rate_sq += r * r;
                a.rate_n += 1;
            }
        }
    }
    for a in &mut out {
        a.tau_sq /= (steps + 1) as f64;
        a.rate_sq /= a.rate_n.max(1) as f64;
    }
    out
}

impl Config {
    /// Derives the keys given as `"auto"` (recorded by the loader) for the arm in `model` along
    /// this config's reference, writes them into the config and records them in
    /// [`Config::design`]; a no-op when no key is `"auto"`. Fails, naming the first `"auto"`
    /// key, when the model cannot be read or there is no reference.
    pub fn resolve_design(&mut self, model: &Path) -> Result<(), ConfigError> {
        let Some(auto) = self.design.as_ref().map(|d| d.auto.clone()) else {
            return Ok(());
        };
        if auto.is_empty() {
            self.design = None;
            return Ok(());
        }
        let err = |message: String| ConfigError::Key {
            origin: self.origin.clone(),
            key: auto[0].clone(),
            message,
        };
        let mj = crate::mujoco::Model::from_xml(model)
            .map_err(|e| err(format!("\"auto\" derives it from the model: {e}")))?;
        let chain = Chain::from_model(&mj)
            .map_err(|e| err(format!("\"auto\" derives it from the model: {e}")))?;
        let names = chain.robot().joint_names();
        let trajectory = self.trajectory.as_ref().ok_or_else(|| {
            err(format!(
                "\"auto\" derives it from the reference, and {} has none: give [trajectory] \
                 (trajectory.offset_rad, amplitude_rad, period_s, phase_rad)",
                model.display()
            ))
        })?;
        let joints = Joints {
            origin: &self.origin,
            model,
            names: &names,
        };
        let reference = trajectory.bind(&joints)?;
        let is = |key: &str| auto.iter().any(|a| a == key);
        if is("nn.hidden") {
            self.nn.hidden = HIDDEN;
        }
        let dt = self.sim.dt_s;
        let beta = network_factor(self.nn.hidden, self.nn.init_range, self.nn.activation);
        let gain = input_gain(self.nn.hidden, self.nn.init_range, self.nn.activation);
        // The gains the run uses: derived, or as given.
        let given = |p: Option<&PerJoint>, j: usize| match p {
            Some(PerJoint::All(v)) => Some(*v),
            Some(PerJoint::Each(v)) => v.get(j).copied(),
            None => None,
        };
        let pd_given = self.pd.clone();
        let scales = scales_output(&auto);
        let band = self
            .nn
            .robust
            .as_ref()
            .and_then(|r| r.auto_output_band_nm)
            .unwrap_or([TORQUE_LOW_NM, TORQUE_HIGH_NM]);
        let per_joint = along(chain, &reference)
            .into_iter()
            .zip(&names)
            .enumerate()
            .map(|(j, (a, name))| {
                let kp = (a.m_jj_max * OMEGA_N * OMEGA_N).max(a.g_max / SAG_RAD);
                let kd = 2.0 * ZETA * (kp * a.m_jj_max).sqrt();
                let rate_rms = a.rate_sq.sqrt();
                let rate = a.rate.max(a.tau_max / SETTLE_S).max(RATE_FLOOR);
                let run_kp = match is("pd.kp") {
                    true => Some(kp),
                    false => given(pd_given.as_ref().map(|p| &p.kp), j),
                };
                let run_kd = match is("pd.kd") {
                    true => Some(kd),
                    false => given(pd_given.as_ref().map(|p| &p.kd), j),
                };
                let cap = match (run_kp, run_kd) {
                    (Some(p), Some(d)) if gain > 0.0 => PD_SHARE * p.min(d) / gain,
                    _ => f64::INFINITY,
                };
                let s = if scales {
                    output_scale(a.tau_max, band)
                        .min(cap)
                        .max(OUTPUT_SCALE_FLOOR)
                } else {
                    1.0
                };
                let beta_j = 1.0 + s * s * (beta - 1.0);
                JointDesign {
                    joint: name.clone(),
                    m_jj_max: a.m_jj_max,
                    g_max_nm: a.g_max,
                    tau_star_max_nm: a.tau_max,
                    tau_star_rms_nm: a.tau_sq.sqrt(),
                    tau_star_rate_nm_s: a.rate,
                    tau_star_rate_rms_nm_s: rate_rms,
                    rate_used_nm_s: rate,
                    kp,
                    kd,
                    alpha: KAPPA * rate / beta_j,
                    delta: DELTA_STEPS * KAPPA * rate * dt,
                    output_scale: s,
                    output_scale_cap: if scales && cap.is_finite() { cap } else { 0.0 },
                    network_factor: beta_j,
                    sigma_w2_radius: SIGMA_W2_RADIUS * s,
                    projection_b_w2: PROJECTION_B_W2 * s,
                }
            })
            .collect::<Vec<_>>();
        let each = |f: fn(&JointDesign) -> f64| PerJoint::Each(per_joint.iter().map(f).collect());
        if let Some(pd) = &mut self.pd {
            if is("pd.kp") {
                pd.kp = each(|j| j.kp);
            }
            if is("pd.kd") {
                pd.kd = each(|j| j.kd);
            }
        }
        if is("nn.alpha") {
            self.nn.alpha = each(|j| j.alpha);
        }
        if is("nn.delta") {
            self.nn.delta = each(|j| j.delta);
        }
        let inputs: usize = self.nn.inputs.iter().map(|i| i.width(names.len())).sum();
        let (w1_radius, b_w1) = hidden_layer(self.nn.hidden, inputs, self.nn.init_range);
        let (sigma_w1_radius, projection_b_w1) = (
            is("nn.robust.sigma_w1_radius").then_some(w1_radius),
            is("nn.robust.projection_b_w1").then_some(b_w1),
        );
        if let Some(robust) = &mut self.nn.robust {
            if let Some(v) = sigma_w1_radius {
                robust.sigma_w1_radius = Some(v);
            }
            if let Some(v) = projection_b_w1 {
                robust.projection_b_w1 = Some(v);
            }
        }
        self.design = Some(Design {
            auto,
            hidden: self.nn.hidden,
            network_factor: beta,
            input_gain: gain,
            sigma_w1_radius,
            projection_b_w1,
            rule: Rule {
                omega_n_rad_s: OMEGA_N,
                zeta: ZETA,
                sag_rad: SAG_RAD,
                kappa: KAPPA,
                delta_s: DELTA_STEPS * KAPPA * dt,
                delta_steps: Some(DELTA_STEPS),
                horizon_s: HORIZON_S,
                settle_s: SETTLE_S,
                rate_window_s: RATE_WINDOW_S,
                output_band_nm: scales.then_some(band),
                pd_share: scales.then_some(PD_SHARE),
            },
            joints: per_joint,
        });
        let origin = self.origin.clone();
        self.validate(&origin)
    }
}

impl std::fmt::Display for Design {
    /// The derived numbers as TOML comment lines (what `smfel config` prints first).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "# design (\"auto\": {}): nn.hidden = {}, identity (15) bracket beta = {:.4}",
            self.auto.join(", "),
            self.hidden,
            self.network_factor
        )?;
        if self.sigma_w1_radius.is_some() || self.projection_b_w1.is_some() {
            let show = |v: Option<f64>| v.map_or("as given".to_string(), |v| format!("{v:.4}"));
            writeln!(
                f,
                "# hidden layer: sigma_w1_radius {}, projection_b_w1 {}",
                show(self.sigma_w1_radius),
                show(self.projection_b_w1)
            )?;
        }
        writeln!(
            f,
            "# joint: M_jj,max (kg m^2), |G|max, |tau*|max, RMS tau* (N m), rate (N m/s) -> kp, kd, alpha, delta"
        )?;
        let scaled = scales_output(&self.auto);
        for j in &self.joints {
            writeln!(
                f,
                "#   {}: {:.4}, {:.4}, {:.4}, {:.4}, {:.4} -> {:.4}, {:.4}, {:.4}, {:.6}",
                j.joint,
                j.m_jj_max,
                j.g_max_nm,
                j.tau_star_max_nm,
                j.tau_star_rms_nm,
                j.rate_used_nm_s,
                j.kp,
                j.kd,
                j.alpha,
                j.delta
            )?;
            if scaled {
                writeln!(
                    f,
                    "#     output scale {:.4} (PD cap {:.4}), beta {:.4}, sigma_w2_radius {:.4}, projection_b_w2 {:.4}",
                    j.output_scale,
                    j.output_scale_cap,
                    j.network_factor,
                    j.sigma_w2_radius,
                    j.projection_b_w2
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bracket_of_identity_15_at_the_initial_weights() {
        // tanh in ±1: E[sech² u] = tanh(1) / 1.
        let b = network_factor(200, 1.0, Activation::Tanh);
        let exact = 1.0 + 200.0 / 3.0 * 1f64.tanh();
        assert!((b - exact).abs() < 1e-4, "{b} vs {exact}");
        assert_eq!(network_factor(5, 0.0, Activation::Logistic), 1.0);
    }

    #[test]
    fn the_input_gain_is_the_rms_slope_of_random_initial_networks() {
        // Closed form for tanh in ±1: E[sech⁴ u] = ∫₀¹ sech⁴ = tanh 1 − tanh³ 1 / 3.
        let t = 1f64.tanh();
        let exact = (200.0 / 9.0 * (t - t.powi(3) / 3.0)).sqrt();
        let g = input_gain(200, 1.0, Activation::Tanh);
        assert!((g - exact).abs() < 1e-4, "{g} vs {exact}");
        // Against networks drawn as the controller draws them (W1, w2 uniform in ±1): the RMS
        // of Σ_i w2_i f'(b_i) W1_ie over 4000 draws within 5 % of g.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let draws = 4000;
        let mut sq = 0.0;
        for _ in 0..draws {
            let mut slope = 0.0;
            for _ in 0..200 {
                let (w2, w1e, b): (f64, f64, f64) = (
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                );
                slope += w2 * (1.0 - b.tanh().powi(2)) * w1e;
            }
            sq += slope * slope;
        }
        let rms = (sq / draws as f64).sqrt();
        assert!((rms / g - 1.0).abs() < 0.05, "{rms} vs {g}");
        assert_eq!(input_gain(200, 0.0, Activation::Tanh), 0.0);
    }

    #[test]
    fn auto_keys_are_taken_and_others_left() {
        let mut t: toml::Table = "[pd]\nkp = \"auto\"\nkd = 3.0\n[nn]\nhidden = \"auto\"\n"
            .parse()
            .unwrap();
        assert_eq!(take_auto(&mut t), vec!["pd.kp", "nn.hidden"]);
        assert_eq!(t["pd"]["kd"].as_float(), Some(3.0));
        assert_eq!(t["nn"]["hidden"].as_integer(), Some(200));
    }
}
