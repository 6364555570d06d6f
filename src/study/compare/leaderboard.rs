//! The arithmetic of the robustness leaderboard (`smfel compare --levels`), on cells as
//! `robustness.csv` gives them, nothing else:
//!
//! * a cell **succeeds** when it completed (no divergence, no failure) and its max-over-joints
//!   RMS e after the transient is ≤ the threshold; it succeeds **relatively** when it completed
//!   and that RMS is ≤ [`RELATIVE_FACTOR`] × the RMS of the same controller's level-0 cell of
//!   the same criterion and seed (its own nominal; none when that cell did not complete);
//! * per controller × criterion: the **success fraction** (and the relative one) over its
//!   cells (levels, signs and seeds);
//! * per controller: **score** = the mean over the criteria of the success fractions, the
//!   **relative score** likewise, **CVaR₀.₅** = the mean of the worst (largest) half of the
//!   RMS e over its cells that completed (⌈n/2⌉ of n), the **failure rate** = the share of
//!   all its cells that did not succeed (diverged, failed or over the threshold), the number
//!   that **diverged**, the **worst case** (the largest RMS e of the cells that completed) and
//!   the **rank** (1 = best: by score, then relative score, then failure rate, then CVaR; the
//!   study's controller order breaks a tie). A cell that did not complete is in the failure
//!   rate and the diverged count, not in CVaR and the worst case: as +∞ it would make both
//!   infinite for every controller of the paper arm's study (each diverges under the 16–40 ms
//!   actuator delays).

/// The relative criterion: a cell within this factor of its controller's own nominal.
pub const RELATIVE_FACTOR: f64 = 2.0;

/// The tail of the CVaR: the worst half.
pub const CVAR_ALPHA: f64 = 0.5;

/// One cell of a level study, as the leaderboard reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelCell {
    /// The controller's name.
    pub controller: String,
    /// The criterion (scenario kind).
    pub criterion: String,
    /// The level (0: nominal).
    pub level: usize,
    /// "+", "-" or "" (level 0, or a criterion without a sign).
    pub sign: String,
    /// The criterion's magnitude at this level and sign.
    pub magnitude: f64,
    /// The seed.
    pub seed: u64,
    /// Whether the run completed (not diverged, failed, interrupted or skipped).
    pub completed: bool,
    /// Whether it diverged.
    pub diverged: bool,
    /// The max-over-joints RMS e after the transient (rad), when it ran.
    pub rms_e_rad: Option<f64>,
}

impl LevelCell {
    /// Whether it succeeded against the absolute threshold.
    pub fn succeeds(&self, threshold_rad: f64) -> bool {
        self.completed && self.rms_e_rad.is_some_and(|e| e <= threshold_rad)
    }

    /// Its RMS e for the CVaR and the worst case: none when it did not complete.
    pub fn tail_value(&self) -> Option<f64> {
        match (self.completed, self.rms_e_rad) {
            (true, Some(e)) if !e.is_nan() => Some(e),
            _ => None,
        }
    }
}

/// A controller × criterion entry.
#[derive(Debug, Clone, PartialEq)]
pub struct CriterionScore {
    /// The criterion.
    pub criterion: String,
    /// Its cells.
    pub cells: usize,
    /// Success fraction (absolute threshold).
    pub success: f64,
    /// Success fraction of the relative criterion.
    pub relative: f64,
}

/// A controller's line of the leaderboard.
#[derive(Debug, Clone, PartialEq)]
pub struct Standing {
    /// The controller.
    pub controller: String,
    /// Per criterion, in study order.
    pub criteria: Vec<CriterionScore>,
    /// Mean over the criteria of the success fractions.
    pub score: f64,
    /// Mean over the criteria of the relative success fractions.
    pub relative_score: f64,
    /// CVaR₀.₅ of the RMS e over its cells that completed (rad; NaN when none did).
    pub cvar_rms_e_rad: f64,
    /// Share of its cells that did not succeed.
    pub failure_rate: f64,
    /// Cells that diverged.
    pub diverged: usize,
    /// Cells.
    pub cells: usize,
    /// The largest RMS e of its cells that completed (rad; NaN when none did).
    pub worst_rms_e_rad: f64,
    /// 1 = best.
    pub rank: usize,
}

/// The mean of the worst (largest) ⌈α n⌉ of `values`; `None` when empty.
pub fn cvar(values: &[f64], alpha: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    let k = ((alpha * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[..k].iter().sum::<f64>() / k as f64)
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// The leaderboard of `cells` (controllers and criteria in order of first appearance), in
/// rank order.
pub fn leaderboard(cells: &[LevelCell], threshold_rad: f64) -> Vec<Standing> {
    let mut controllers: Vec<&str> = Vec::new();
    let mut criteria: Vec<&str> = Vec::new();
    for c in cells {
        if !controllers.contains(&c.controller.as_str()) {
            controllers.push(&c.controller);
        }
        if !criteria.contains(&c.criterion.as_str()) {
            criteria.push(&c.criterion);
        }
    }
    let nominal = |c: &LevelCell| {
        cells
            .iter()
            .find(|n| {
                n.level == 0
                    && n.controller == c.controller
                    && n.criterion == c.criterion
                    && n.seed == c.seed
            })
            .filter(|n| n.completed)
            .and_then(|n| n.rms_e_rad)
    };
    let relative_ok = |c: &LevelCell| {
        c.completed
            && match (c.rms_e_rad, nominal(c)) {
                (Some(e), Some(n)) => e <= RELATIVE_FACTOR * n,
                _ => false,
            }
    };
    let mut standings: Vec<Standing> = controllers
        .iter()
        .map(|&controller| {
            let mine: Vec<&LevelCell> = cells
                .iter()
                .filter(|c| c.controller == controller)
                .collect();
            let per: Vec<CriterionScore> = criteria
                .iter()
                .map(|&criterion| {
                    let these: Vec<&&LevelCell> =
                        mine.iter().filter(|c| c.criterion == criterion).collect();
                    let n = these.len();
                    let frac = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
                    CriterionScore {
                        criterion: criterion.to_string(),
                        cells: n,
                        success: frac(these.iter().filter(|c| c.succeeds(threshold_rad)).count()),
                        relative: frac(these.iter().filter(|c| relative_ok(c)).count()),
                    }
                })
                .collect();
            let tail: Vec<f64> = mine.iter().filter_map(|c| c.tail_value()).collect();
            let ok = mine.iter().filter(|c| c.succeeds(threshold_rad)).count();
            Standing {
                controller: controller.to_string(),
                score: mean(per.iter().map(|p| p.success)),
                relative_score: mean(per.iter().map(|p| p.relative)),
                criteria: per,
                cvar_rms_e_rad: cvar(&tail, CVAR_ALPHA).unwrap_or(f64::NAN),
                failure_rate: if mine.is_empty() {
                    0.0
                } else {
                    (mine.len() - ok) as f64 / mine.len() as f64
                },
                diverged: mine.iter().filter(|c| c.diverged).count(),
                cells: mine.len(),
                worst_rms_e_rad: tail.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
                rank: 0,
            }
        })
        .collect();
    // Stable: equal standings keep the study's order.
    standings.sort_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(b.relative_score.total_cmp(&a.relative_score))
            .then(a.failure_rate.total_cmp(&b.failure_rate))
            .then(a.cvar_rms_e_rad.total_cmp(&b.cvar_rms_e_rad))
    });
    for (i, s) in standings.iter_mut().enumerate() {
        s.rank = i + 1;
    }
    standings
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(controller: &str, criterion: &str, level: usize, seed: u64, rms: f64) -> LevelCell {
        LevelCell {
            controller: controller.into(),
            criterion: criterion.into(),
            level,
            sign: String::new(),
            magnitude: level as f64,
            seed,
            completed: true,
            diverged: false,
            rms_e_rad: Some(rms),
        }
    }

    #[test]
    fn cvar_is_the_mean_of_the_worst_half() {
        assert_eq!(cvar(&[1.0, 4.0, 2.0, 3.0], 0.5), Some(3.5));
        // ⌈5/2⌉ = 3 of 5: 5, 4, 3.
        assert_eq!(cvar(&[5.0, 1.0, 3.0, 2.0, 4.0], 0.5), Some(4.0));
        assert_eq!(cvar(&[7.0], 0.5), Some(7.0));
        assert_eq!(cvar(&[1.0, f64::INFINITY], 0.5), Some(f64::INFINITY));
        assert_eq!(cvar(&[], 0.5), None);
    }

    #[test]
    fn a_hand_made_table_scores_as_defined() {
        let t = 0.01;
        // Controller a: criterion x, levels 0..2 over seeds 1, 2: 0.004, 0.006, 0.02 (seed 1)
        // and 0.004, 0.0105, 0.011 (seed 2): 3 of 6 within 10 mrad; relative to 0.004: ≤ 0.008
        // are 0.004, 0.006 (seed 1), 0.004 (seed 2): 3 of 6.
        // Criterion y: level 0 0.005, level 1 diverged (seed 1); seed 2: 0.005, 0.012:
        // 2 of 4 absolute; relative ≤ 0.01: 0.005, 0.005: 2 of 4 (the diverged one fails).
        let mut cells = vec![
            cell("a", "x", 0, 1, 0.004),
            cell("a", "x", 1, 1, 0.006),
            cell("a", "x", 2, 1, 0.02),
            cell("a", "x", 0, 2, 0.004),
            cell("a", "x", 1, 2, 0.0105),
            cell("a", "x", 2, 2, 0.011),
            cell("a", "y", 0, 1, 0.005),
            LevelCell {
                completed: false,
                diverged: true,
                rms_e_rad: Some(0.001),
                ..cell("a", "y", 1, 1, 0.0)
            },
            cell("a", "y", 0, 2, 0.005),
            cell("a", "y", 1, 2, 0.012),
        ];
        // Controller b: everything at 1 mrad but for one cell at 30 mrad.
        for crit in ["x", "y"] {
            for seed in [1, 2] {
                for level in 0..if crit == "x" { 3 } else { 2 } {
                    cells.push(cell("b", crit, level, seed, 0.001));
                }
            }
        }
        cells.last_mut().unwrap().rms_e_rad = Some(0.03);
        let board = leaderboard(&cells, t);
        assert_eq!(board.len(), 2);
        let (b, a) = (&board[0], &board[1]);
        assert_eq!((b.controller.as_str(), b.rank), ("b", 1));
        assert_eq!((a.controller.as_str(), a.rank), ("a", 2));
        assert_eq!(a.criteria[0].success, 0.5);
        assert_eq!(a.criteria[0].relative, 0.5);
        assert_eq!(a.criteria[1].success, 0.5);
        assert_eq!(a.criteria[1].relative, 0.5);
        assert_eq!(a.score, 0.5);
        assert_eq!(a.relative_score, 0.5);
        assert_eq!(a.diverged, 1);
        // 5 of 10 cells succeed (3 of x, 2 of y): the failure rate is 5 / 10.
        assert_eq!(a.failure_rate, 0.5);
        // CVaR and worst over the 9 completed cells (the diverged one's 1 mrad left out): the
        // worst ⌈9/2⌉ = 5 are 20, 12, 11, 10.5 and 6 mrad.
        assert_eq!(a.worst_rms_e_rad, 0.02);
        assert!(
            (a.cvar_rms_e_rad - 0.0119).abs() < 1e-15,
            "{}",
            a.cvar_rms_e_rad
        );
        // b: x all succeed (1), y: 3 of 4 (0.75): score 0.875; the 30 mrad cell also fails
        // relatively (> 2 × 1 mrad).
        assert_eq!(b.criteria[1].success, 0.75);
        assert_eq!(b.score, 0.875);
        assert_eq!(b.relative_score, 0.875);
        assert_eq!(b.worst_rms_e_rad, 0.03);
        // CVaR over b's 10 cells: the worst 5 are 0.03 and four at 0.001.
        assert!((b.cvar_rms_e_rad - (0.03 + 4.0 * 0.001) / 5.0).abs() < 1e-15);
        assert!((b.failure_rate - 0.1).abs() < 1e-15);
    }

    #[test]
    fn a_diverged_cell_fails_even_with_a_small_error() {
        let c = LevelCell {
            completed: false,
            diverged: true,
            ..cell("a", "x", 3, 1, 1e-6)
        };
        assert!(!c.succeeds(0.01));
        let board = leaderboard(&[cell("a", "x", 0, 1, 1e-3), c], 0.01);
        assert_eq!(board[0].criteria[0].success, 0.5);
        assert_eq!(board[0].criteria[0].relative, 0.5);
        assert_eq!(board[0].failure_rate, 0.5);
    }
}
