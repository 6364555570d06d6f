//! Robust variants of the sliding-mode law (10): terms from adaptive control that keep the
//! weights bounded, none of which is in the paper. Each is off unless the config's
//! `[nn.robust]` table turns it on; with all of them off, [`Robust`] is law (10) itself (the
//! same floating-point operations, so the paper arm's outputs stay byte-identical).
//!
//! With the rates of law (10) written Ẇ1_ij = L1_ij, ẇ2_i = L2_i (see [`SlidingMode`]), a
//! step of [`Robust`] is, over dt, with every rate taken at step k (forward Euler):
//!
//! ```text
//! |s_c| ≤ d0 (dead zone)                  → no change at all (weights and α)
//! otherwise
//!   Ẇ1_ij = L1_ij(α(k)) − (κ |s_c| + σ_s(‖W1‖)) w1_ij
//!   ẇ2_i  = L2_i(α(k))  − (κ |s_c| + σ_s(‖w2_h‖)) w2_i      (i = 1..n, hidden)
//!   ẇ2_(n+1) = L2_(n+1)(α(k))         (output bias: leaked as the hidden w2 only with leak_bias)
//!   then W1_i ← W1_i · min(1, B_W1/‖W1_i‖),  w2_i ← clamp(w2_i, −B_W2, B_W2)   (projection)
//!   α̇ = γ |s_c| − γ ν α, α kept in [α_min, α_max]             (adaptive α)
//! ```
//!
//! By default the output bias w2_(n+1) is left out of the leakage and the projection: in a
//! small network it is what carries the slowly varying torque the arm needs (gravity, up to
//! ≈ 80 N m at the paper arm's joint 1), the part that the bias-only integrator shows stays
//! bounded on its own (README, ablations), and Theorem 2.2's B_W2 bounds the hidden w2_i
//! only. With [`Robust::leak_bias`] the leakage terms act on it too (and the σ-modification's
//! w2 norm includes it), as in Lewis et al.'s form, where the thresholds are weights like any
//! other; the projection never clamps it. W1's bias column is part of its rows, as in
//! B_W1 ≥ ‖W1_i‖.

use super::law::{Leakage, LearningLaw, SlidingMode};
use super::network::Network;

/// Switching σ-modification (Ioannou and Kokotović 1983; Ioannou and Sun, *Robust Adaptive
/// Control*, 1996, §8.4.1): a leakage −σ_s W that is zero inside a norm ball of radius M0 and
/// grows continuously to σ0 outside twice that radius,
///
/// ```text
/// σ_s(‖W‖) = 0                   ‖W‖ ≤ M0
///          = σ0 (‖W‖/M0 − 1)     M0 < ‖W‖ ≤ 2 M0
///          = σ0                  ‖W‖ > 2 M0
/// ```
///
/// applied per layer: to W1 with ‖W1‖_F and M0 = `w1_radius`, to the hidden w2 with their
/// Euclidean norm and M0 = `w2_radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaMod {
    /// σ0 (1/s).
    pub sigma: f64,
    /// M0 of W1 (Frobenius norm, bias column included).
    pub w1_radius: f64,
    /// M0 of the hidden w2 (N m).
    pub w2_radius: f64,
}

impl SigmaMod {
    /// σ_s(‖W‖) for a layer with ball radius `m0`.
    #[inline]
    pub fn rate(&self, norm: f64, m0: f64) -> f64 {
        if norm <= m0 {
            0.0
        } else if norm <= 2.0 * m0 {
            self.sigma * (norm / m0 - 1.0)
        } else {
            self.sigma
        }
    }
}

/// Projection of the weights onto the set of assumption (6) (Ioannou and Sun 1996, §8.5.5;
/// the discrete-time form, Goodwin and Sin 1984: the Euclidean projection after each step):
/// every row of W1 into the ball ‖W1_i‖ ≤ B_W1, every hidden w2_i into [−B_W2, B_W2]. The set
/// is a product of balls, so its Euclidean projection is the per-row rescaling and the
/// per-entry clamp. With it, B_W1 and B_W2 of Theorem 2.2 are design constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// B_W1, the radius of each row of W1 (bias column included).
    pub b_w1: f64,
    /// B_W2, the bound on each hidden |w2_i| (N m).
    pub b_w2: f64,
}

impl Projection {
    /// Projects the weights of `net` onto the set; the output bias is left alone.
    pub fn apply(&self, net: &mut Network) {
        // An RBF network's W1 are its fixed centres: not projected.
        let hidden = net.trains_hidden();
        let (w1, w2, _, _, _) = net.parts_mut();
        for i in (0..w1.nrows()).filter(|_| hidden) {
            let mut norm2 = 0.0;
            for j in 0..w1.ncols() {
                norm2 += w1[(i, j)] * w1[(i, j)];
            }
            let norm = norm2.sqrt();
            if norm > self.b_w1 {
                let scale = self.b_w1 / norm;
                for j in 0..w1.ncols() {
                    w1[(i, j)] *= scale;
                }
            }
        }
        let n = w1.nrows();
        for w in w2.iter_mut().take(n) {
            *w = w.clamp(-self.b_w2, self.b_w2);
        }
    }
}

/// Adaptive α with leakage, α̇ = γ |s_c| − γ ν α, kept within [α_min, α_max]: the gain rises
/// while the learning error is large and decays towards |s_c|/ν when it is small (the gain
/// adaptation of sliding-mode learning controllers, e.g. Kayacan et al.'s fuzzy-neural
/// sliding-mode learning; the −γνα term is a σ-modification of α itself).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveAlpha {
    /// γ (1/s per N m of |s_c|, so that γ |s_c| is in N m/s²).
    pub gamma: f64,
    /// ν (N m of |s_c| per N m/s of α; α settles at |s_c|/ν).
    pub nu: f64,
    /// α_min (N m/s).
    pub alpha_min: f64,
    /// α_max (N m/s).
    pub alpha_max: f64,
}

impl AdaptiveAlpha {
    /// α(k+1) from α(k) and s_c(k) over `dt_s` (forward Euler, then clamped).
    #[inline]
    pub fn step(&self, alpha: f64, s_c: f64, dt_s: f64) -> f64 {
        let rate = self.gamma * s_c.abs() - self.gamma * self.nu * alpha;
        (alpha + dt_s * rate).clamp(self.alpha_min, self.alpha_max)
    }
}

/// Law (10) with the robust terms of this module; all `None`/zero is law (10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robust {
    /// Law (10); with [`AdaptiveAlpha`] its α is the current α(k).
    pub law: SlidingMode,
    /// Dead zone d0 on |s_c| = |τc| (N m): no learning while |s_c| ≤ d0 (Peterson and
    /// Narendra 1982; Ioannou and Sun §8.4.4). 0 = off.
    pub dead_zone_nm: f64,
    /// e-modification κ (Narendra and Annaswamy 1987): leakage −κ |s_c| W. By (20),
    /// s_c = τc = kD s_p, so this is Lewis, Yesildirek and Liu's (1996) −κ ‖r‖ Ŵ with the
    /// filtered error r = s_p, scaled by kD; it vanishes on the sliding surface. 1/(N m s);
    /// 0 = off.
    pub e_mod_kappa: f64,
    /// Switching σ-modification, if on.
    pub sigma: Option<SigmaMod>,
    /// Projection onto the set of (6), if on.
    pub projection: Option<Projection>,
    /// Adaptive α, if on.
    pub adaptive: Option<AdaptiveAlpha>,
    /// Whether the e- and σ-modification leak the output bias w2_(n+1) too (default false).
    pub leak_bias: bool,
}

impl Robust {
    /// The paper's law (10), with nothing added.
    pub fn paper(law: SlidingMode) -> Self {
        Robust {
            law,
            dead_zone_nm: 0.0,
            e_mod_kappa: 0.0,
            sigma: None,
            projection: None,
            adaptive: None,
            leak_bias: false,
        }
    }

    /// Whether every robust term is off, so that a step is exactly law (10).
    pub fn is_paper(&self) -> bool {
        self.dead_zone_nm == 0.0
            && self.e_mod_kappa == 0.0
            && self.sigma.is_none()
            && self.projection.is_none()
            && self.adaptive.is_none()
    }

    /// The current α (N m/s): the configured one, or α(k) under [`AdaptiveAlpha`].
    pub fn alpha(&self) -> f64 {
        self.law.alpha
    }

    /// One step with every term, whichever are on (the general path; [`LearningLaw::learn`]
    /// takes it unless [`Robust::is_paper`]): law (10)'s step ([`SlidingMode::step`]) with the
    /// leakage around it, then the projection and the adaptive α.
    pub fn learn_robust(&mut self, net: &mut Network, s_c: f64, dt_s: f64) {
        if s_c.abs() <= self.dead_zone_nm && self.dead_zone_nm > 0.0 {
            return;
        }
        let e_mod = self.e_mod_kappa * s_c.abs();
        let n = net.hidden();
        let (leak1, leak2) = match &self.sigma {
            Some(s) => {
                let mut h2 = 0.0;
                for w in net.w2().iter().take(if self.leak_bias { n + 1 } else { n }) {
                    h2 += w * w;
                }
                (
                    e_mod + s.rate(net.w1().norm(), s.w1_radius),
                    e_mod + s.rate(h2.sqrt(), s.w2_radius),
                )
            }
            None => (e_mod, e_mod),
        };
        let leak = Leak {
            w1: dt_s * leak1,
            w2: dt_s * leak2,
            bias: self.leak_bias,
        };
        self.law.step(net, s_c, dt_s, &leak);
        if let Some(p) = &self.projection {
            p.apply(net);
        }
        if let Some(a) = &self.adaptive {
            self.law.alpha = a.step(self.law.alpha, s_c, dt_s);
        }
    }
}

/// The leakage of one step: w(k+1) = law (10)'s value − dt · rate · w(k), with the rates of
/// the e- and σ-modification (times dt) for W1 and the hidden w2; the output bias takes the
/// w2 rate only with [`Robust::leak_bias`].
struct Leak {
    w1: f64,
    w2: f64,
    bias: bool,
}

impl Leakage for Leak {
    #[inline]
    fn w1(&self, w: f64, next: f64) -> f64 {
        next - self.w1 * w
    }
    #[inline]
    fn w2(&self, w: f64, next: f64) -> f64 {
        next - self.w2 * w
    }
    #[inline]
    fn bias(&self, w: f64, next: f64) -> f64 {
        if self.bias {
            next - self.w2 * w
        } else {
            next
        }
    }
}

impl LearningLaw for Robust {
    fn name(&self) -> &'static str {
        if self.is_paper() {
            "sliding_mode"
        } else {
            "sliding_mode_robust"
        }
    }
    fn alpha(&self) -> f64 {
        Robust::alpha(self)
    }

    fn learn(&mut self, net: &mut Network, s_c: f64, dt_s: f64) {
        if self.is_paper() {
            self.law.learn(net, s_c, dt_s);
        } else {
            self.learn_robust(net, s_c, dt_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::fel::network::tests::net;

    const LAW: SlidingMode = SlidingMode {
        alpha: 300.0,
        delta: 0.05,
    };

    fn paper_step(n: &mut Network, s_c: f64, dt_s: f64) {
        let mut law = LAW;
        law.learn(n, s_c, dt_s);
    }

    fn ready() -> Network {
        let mut n = net();
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        n.forward();
        n
    }

    fn bits(n: &Network) -> Vec<u64> {
        n.w1()
            .iter()
            .chain(n.w2().iter())
            .map(|w| w.to_bits())
            .collect()
    }

    /// Every term at zero (and the projection radii and α limits out of reach): the general
    /// path is law (10) to the last bit, over many steps and both signs of s_c.
    #[test]
    fn with_its_parameters_at_zero_the_general_path_is_law_10() {
        let zero = Robust {
            law: LAW,
            dead_zone_nm: 0.0,
            e_mod_kappa: 0.0,
            sigma: Some(SigmaMod {
                sigma: 0.0,
                w1_radius: 1.0,
                w2_radius: 1.0,
            }),
            projection: Some(Projection {
                b_w1: f64::INFINITY,
                b_w2: f64::INFINITY,
            }),
            adaptive: Some(AdaptiveAlpha {
                gamma: 0.0,
                nu: 0.0,
                alpha_min: 0.0,
                alpha_max: f64::INFINITY,
            }),
            leak_bias: true,
        };
        let (mut a, mut b) = (ready(), ready());
        let (mut paper, mut general) = (LAW, zero);
        for k in 0..200 {
            let s_c = 3.0 * ((k as f64) * 0.37).sin() - 0.2;
            paper.learn(&mut a, s_c, 1e-3);
            general.learn_robust(&mut b, s_c, 1e-3);
            a.forward();
            b.forward();
        }
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(general.alpha(), 300.0);
        assert_ne!(bits(&a), bits(&ready()), "it learned");
        assert!(Robust::paper(LAW).is_paper() && !zero.is_paper());
    }

    /// Each term alone at its no-op value takes the general path and is law (10) to the bit.
    #[test]
    fn each_term_alone_at_zero_is_law_10() {
        let p = Robust::paper(LAW);
        let each = [
            Robust {
                dead_zone_nm: 1e-300,
                ..p
            },
            Robust {
                e_mod_kappa: 0.0,
                leak_bias: true,
                sigma: Some(SigmaMod {
                    sigma: 0.0,
                    w1_radius: 1e-3,
                    w2_radius: 1e-3,
                }),
                ..p
            },
            Robust {
                projection: Some(Projection {
                    b_w1: 1e12,
                    b_w2: 1e12,
                }),
                ..p
            },
            Robust {
                adaptive: Some(AdaptiveAlpha {
                    gamma: 0.0,
                    nu: 1.0,
                    alpha_min: 300.0,
                    alpha_max: 300.0,
                }),
                ..p
            },
        ];
        for mut r in each {
            assert!(!r.is_paper());
            let (mut a, mut b) = (ready(), ready());
            let mut law = LAW;
            for k in 0..100 {
                let s_c = 2.0 * ((k as f64) * 0.3).cos();
                law.learn(&mut a, s_c, 1e-3);
                r.learn(&mut b, s_c, 1e-3);
                a.forward();
                b.forward();
            }
            assert_eq!(bits(&a), bits(&b), "{r:?}");
        }
    }

    /// Dead zone: inside the band nothing moves, not even α; just outside it the step is law
    /// (10)'s.
    #[test]
    fn dead_zone_pauses_learning_inside_the_band() {
        let mut r = Robust {
            dead_zone_nm: 0.5,
            adaptive: Some(AdaptiveAlpha {
                gamma: 10.0,
                nu: 0.1,
                alpha_min: 1.0,
                alpha_max: 1000.0,
            }),
            ..Robust::paper(LAW)
        };
        let mut n = ready();
        for s_c in [0.5, -0.5, 0.3, 0.0] {
            r.learn(&mut n, s_c, 1e-3);
        }
        assert_eq!(bits(&n), bits(&ready()));
        assert_eq!(r.alpha(), 300.0);
        let mut dz = Robust {
            dead_zone_nm: 0.5,
            ..Robust::paper(LAW)
        };
        let (mut a, mut b) = (ready(), ready());
        dz.learn(&mut a, 0.51, 1e-3);
        paper_step(&mut b, 0.51, 1e-3);
        assert_eq!(bits(&a), bits(&b));
    }

    /// e-modification on a hand-worked step: each weight moves by law (10)'s step minus
    /// dt κ |s_c| w, hidden w2 too, the output bias by law (10)'s step alone.
    #[test]
    fn e_modification_by_hand() {
        let (kappa, s_c, dt) = (0.2, -2.0, 1e-3);
        let mut r = Robust {
            e_mod_kappa: kappa,
            ..Robust::paper(LAW)
        };
        let before = ready();
        let mut paper = before.clone();
        paper_step(&mut paper, s_c, dt);
        let mut n = before.clone();
        r.learn(&mut n, s_c, dt);
        let leak = dt * kappa * s_c.abs();
        for (k, (w, (p, w0))) in n
            .w1()
            .iter()
            .zip(paper.w1().iter().zip(before.w1().iter()))
            .enumerate()
        {
            assert!((w - (p - leak * w0)).abs() < 1e-15, "w1[{k}]");
        }
        for i in 0..2 {
            let expected = paper.w2()[i] - leak * before.w2()[i];
            assert!((n.w2()[i] - expected).abs() < 1e-15);
        }
        assert_eq!(n.w2()[2], paper.w2()[2], "the output bias is not leaked");
        // With leak_bias, it is, like the hidden w2.
        let mut r = Robust {
            leak_bias: true,
            ..r
        };
        let mut m = before.clone();
        r.learn(&mut m, s_c, dt);
        let expected = paper.w2()[2] - leak * before.w2()[2];
        assert!((m.w2()[2] - expected).abs() < 1e-15);
        assert_eq!(m.w1(), n.w1());
    }

    /// Switching σ-modification: no leakage inside the ball (the step is law (10)'s), the
    /// ramp between M0 and 2 M0, σ0 beyond; worked by hand for W1.
    #[test]
    fn sigma_modification_leaks_only_outside_the_ball() {
        let s = SigmaMod {
            sigma: 2.0,
            w1_radius: 10.0,
            w2_radius: 10.0,
        };
        assert_eq!(s.rate(9.99, 10.0), 0.0);
        assert_eq!(s.rate(10.0, 10.0), 0.0);
        assert!((s.rate(15.0, 10.0) - 1.0).abs() < 1e-15);
        assert_eq!(s.rate(25.0, 10.0), 2.0);
        // Inside: exactly law (10).
        let mut r = Robust {
            sigma: Some(s),
            ..Robust::paper(LAW)
        };
        let (mut a, mut b) = (ready(), ready());
        r.learn(&mut a, 1.5, 1e-3);
        paper_step(&mut b, 1.5, 1e-3);
        assert_eq!(bits(&a), bits(&b));
        // Outside (‖W1‖ = 1.2 M0 for M0 = ‖W1‖/1.2): σ_s = 0.2 σ0 on W1, none on w2.
        let before = ready();
        let m0 = before.w1().norm() / 1.2;
        let mut r = Robust {
            sigma: Some(SigmaMod {
                sigma: 2.0,
                w1_radius: m0,
                w2_radius: 100.0,
            }),
            ..Robust::paper(LAW)
        };
        let mut n = before.clone();
        r.learn(&mut n, 1.5, 1e-3);
        let mut paper = before.clone();
        paper_step(&mut paper, 1.5, 1e-3);
        let leak = 1e-3 * 2.0 * 0.2;
        for (w, (p, w0)) in n.w1().iter().zip(paper.w1().iter().zip(before.w1().iter())) {
            assert!((w - (p - leak * w0)).abs() < 1e-14);
        }
        assert_eq!(n.w2(), paper.w2());
    }

    /// Projection: after any step the rows of W1 and the hidden w2 are within their radii
    /// (the output bias is free), and a row inside its ball is not touched.
    #[test]
    fn projection_keeps_the_norms_within_the_radii() {
        let p = Projection {
            b_w1: 0.6,
            b_w2: 0.8,
        };
        let mut r = Robust {
            projection: Some(p),
            ..Robust::paper(SlidingMode {
                alpha: 5000.0,
                delta: 0.05,
            })
        };
        let mut n = ready();
        let mut bias_moved = false;
        for k in 0..500 {
            let inputs = [((k as f64) * 0.1).sin(), ((k as f64) * 0.07).cos()];
            n.inputs_mut().copy_from_slice(&inputs);
            n.forward();
            let b = n.w2()[2];
            r.learn(&mut n, 5.0 * ((k as f64) * 0.05).sin() + 1.0, 1e-3);
            bias_moved |= (n.w2()[2] - b).abs() > 0.0;
            for i in 0..2 {
                assert!(
                    n.w1().row(i).norm() <= 0.6 * (1.0 + 1e-15),
                    "row {i} at {k}"
                );
                assert!(n.w2()[i].abs() <= 0.8);
            }
        }
        assert!(bias_moved);
        assert!(n.w2()[2].abs() > 0.8, "the bias is not projected");
        // Row 0 of net() has norm 0.57 < 0.6: untouched; row 1 (0.88) is rescaled onto 0.6.
        let mut m = net();
        p.apply(&mut m);
        assert_eq!(m.w1().row(0), net().w1().row(0));
        assert!((m.w1().row(1).norm() - 0.6).abs() < 1e-15);
        let dir = net().w1().row(1) / net().w1().row(1).norm();
        assert!((m.w1().row(1) / 0.6 - dir).norm() < 1e-15, "same direction");
        assert_eq!(m.w2()[1], -0.8);
    }

    /// Adaptive α by hand, and its limits: α̇ = γ|s_c| − γνα, clamped.
    #[test]
    fn adaptive_alpha_by_hand_and_within_its_limits() {
        let a = AdaptiveAlpha {
            gamma: 50.0,
            nu: 0.01,
            alpha_min: 20.0,
            alpha_max: 400.0,
        };
        // α = 300, s_c = 4: α̇ = 50·4 − 50·0.01·300 = 50; over 1 ms: 300.05.
        assert!((a.step(300.0, -4.0, 1e-3) - 300.05).abs() < 1e-12);
        let mut r = Robust {
            adaptive: Some(a),
            ..Robust::paper(LAW)
        };
        let mut n = ready();
        // The step uses α(k): its weights are law (10)'s at α = 300.
        let mut p = ready();
        r.learn(&mut n, -4.0, 1e-3);
        paper_step(&mut p, -4.0, 1e-3);
        assert_eq!(bits(&n), bits(&p));
        assert!((r.alpha() - 300.05).abs() < 1e-12);
        for k in 0..20_000 {
            let s_c = if k < 10_000 { 1e4 } else { 0.0 };
            r.learn(&mut n, s_c, 1e-3);
            assert!((20.0..=400.0).contains(&r.alpha()), "α = {}", r.alpha());
            if k == 9_999 {
                assert_eq!(r.alpha(), 400.0, "driven to α_max");
            }
        }
        assert_eq!(r.alpha(), 20.0, "decayed to α_min");
    }
}
