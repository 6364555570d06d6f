//! Where an RBF network's centres lie (`nn.rbf_centres`).

use nalgebra::DMatrix;
use rand::Rng;

/// `nn.rbf_centres`: where an RBF network's centres lie, in the scaled inputs' units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RbfCentres {
    /// Uniform in [−1, 1]^d, drawn from `nn.seed` (the default).
    #[default]
    Random,
    /// A grid of k points per input over [−1, 1] (k = ⌊n^(1/d)⌋, k^d ≤ n centres; one point
    /// at 0 when k = 1), the remaining n − k^d centres drawn as for `random`.
    Grid,
}

/// `n` centres for `d` input signals, one per row ([`RbfCentres`]); random ones from `rng`.
/// Allocates (construction, not the per-step path).
pub fn rbf_centres(how: RbfCentres, n: usize, d: usize, rng: &mut impl Rng) -> DMatrix<f64> {
    let mut c = DMatrix::zeros(n, d);
    let mut filled = 0;
    if how == RbfCentres::Grid && d > 0 {
        let mut k = 1usize;
        while (k + 1).checked_pow(d as u32).is_some_and(|m| m <= n) {
            k += 1;
        }
        let at = |i: usize| {
            if k == 1 {
                0.0
            } else {
                -1.0 + 2.0 * i as f64 / (k - 1) as f64
            }
        };
        filled = k.pow(d as u32);
        for r in 0..filled {
            let mut rest = r;
            for j in 0..d {
                c[(r, j)] = at(rest % k);
                rest /= k;
            }
        }
    }
    for r in filled..n {
        for j in 0..d {
            c[(r, j)] = rng.gen_range(-1.0..=1.0);
        }
    }
    c
}
