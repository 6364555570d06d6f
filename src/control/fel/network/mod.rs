//! The two-layer network of each joint's neural feedback controller (NNFC), equation (8).
//!
//! Per joint, a bias-augmented input X (p entries, the bias 1 last), n hidden neurons
//! τH_i = f(Σ_j w1_ij x_j), a bias-augmented hidden output T_H (n + 1 entries, the bias 1 last)
//! and a linear output τn = Σ_i w2_i τH_i. The weights live in nalgebra matrices sized once at
//! construction; the forward pass writes in place and allocates nothing. How the weights learn
//! is a [`super::law::LearningLaw`]'s business.

mod input;
mod rbf;

use nalgebra::{DMatrix, DVector};
use rand::Rng;

pub use self::input::{Input, InputMap, InputScale, Slot};
pub use self::rbf::{rbf_centres, RbfCentres};

/// Activation f(·) of the hidden neurons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// f(z) = tanh z, f'(z) = 1 − tanh² z, B_A = 1.
    Tanh,
    /// f(z) = 1 / (1 + e^−z), f'(z) = f (1 − f), B_A = 1/4.
    Logistic,
}

impl Activation {
    /// B_A, the largest value of f'(·): 1 for tanh, 1/4 for the logistic.
    pub fn max_slope(self) -> f64 {
        match self {
            Activation::Tanh => 1.0,
            Activation::Logistic => 0.25,
        }
    }

    /// f(z) and its derivative f'(z).
    #[inline]
    pub fn eval(self, z: f64) -> (f64, f64) {
        match self {
            Activation::Tanh => {
                let f = z.tanh();
                (f, 1.0 - f * f)
            }
            Activation::Logistic => {
                let f = 1.0 / (1.0 + (-z).exp());
                (f, f * (1.0 - f))
            }
        }
    }
}

/// Weights of one network, as written to `summary.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NetworkWeights {
    /// W1, hidden × inputs, the bias column last.
    #[serde(with = "crate::nonfinite::rows")]
    pub w1: Vec<Vec<f64>>,
    /// W2, one per hidden neuron, the output bias last.
    #[serde(with = "crate::nonfinite::vec")]
    pub w2: Vec<f64>,
}

/// `nn.network`: the kind of each joint's network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NetworkKind {
    /// The paper's two-layer network (8), hidden weights W1 trained (the default).
    #[default]
    Mlp,
    /// A Gaussian radial-basis-function network ([`Network::rbf`]): fixed centres and width,
    /// only the linear output weights w2 trained.
    Rbf,
}

impl NetworkKind {
    /// Whether it is the default, [`NetworkKind::Mlp`].
    pub fn is_mlp(&self) -> bool {
        *self == NetworkKind::Mlp
    }
}

/// One network with a scalar linear output: the two-layer network of equation (8), or a
/// Gaussian RBF network on fixed features ([`Network::rbf`]).
#[derive(Debug, Clone)]
pub struct Network {
    activation: Activation,
    /// γ = 1 / (2σ²) of an RBF network (its W1 rows are then the centres); `None`: the MLP.
    rbf_gain: Option<f64>,
    /// n × p, bias column last.
    w1: DMatrix<f64>,
    /// n + 1, output bias last.
    w2: DVector<f64>,
    /// X, p entries, bias 1 last.
    x: DVector<f64>,
    /// T_H, n + 1 entries, bias 1 last.
    th: DVector<f64>,
    /// A_i = f'(Σ_j w1_ij x_j), n entries.
    a: DVector<f64>,
}

impl Network {
    /// A network with given weights: `w1` is n × p (bias column last), `w2` has n + 1 entries.
    ///
    /// # Panics
    /// If the shapes disagree (a programming error).
    pub fn new(activation: Activation, w1: DMatrix<f64>, w2: DVector<f64>) -> Self {
        let (n, p) = w1.shape();
        assert!(
            n >= 1 && p >= 1,
            "a network needs a hidden neuron and the bias input"
        );
        assert_eq!(
            w2.len(),
            n + 1,
            "w2 must have one entry per hidden neuron plus the bias"
        );
        let mut x = DVector::zeros(p);
        x[p - 1] = 1.0;
        let mut th = DVector::zeros(n + 1);
        th[n] = 1.0;
        Network {
            activation,
            rbf_gain: None,
            w1,
            w2,
            x,
            th,
            a: DVector::zeros(n),
        }
    }

    /// A Gaussian RBF network: hidden unit i outputs τH_i = exp(−‖x − c_i‖² / (2σ²)) of the
    /// input signals x (the bias entry excluded), `centres` n × (p − 1) holding c_i in its
    /// rows, `width_s` = σ > 0; τn = Σ_i w2_i τH_i + w2_bias as in (8), `w2` n + 1 entries.
    /// The centres are stored as W1 (its bias column 0) and no law moves them: the slopes A_i
    /// are 0, so the gradient law's W1 step vanishes, and law (10) and its robust variants
    /// skip W1 ([`Network::trains_hidden`]). Law (10) on it is a normalised sign-error LMS on
    /// fixed features: ẇ2 = −(T_H / T_HᵀT_H) α sgn(s_c).
    ///
    /// # Panics
    /// If the shapes disagree or σ is not > 0 (a programming error; configs are checked).
    pub fn rbf(centres: DMatrix<f64>, width_s: f64, w2: DVector<f64>) -> Self {
        assert!(width_s > 0.0, "an RBF width must be > 0");
        let (n, m) = centres.shape();
        let w1 = DMatrix::from_fn(n, m + 1, |i, j| if j < m { centres[(i, j)] } else { 0.0 });
        let mut net = Network::new(Activation::Tanh, w1, w2);
        net.rbf_gain = Some(1.0 / (2.0 * width_s * width_s));
        net
    }

    /// Whether a law trains the hidden weights W1: true for the MLP (8), false for an RBF
    /// network (its W1 are the fixed centres).
    pub fn trains_hidden(&self) -> bool {
        self.rbf_gain.is_none()
    }

    /// The kind.
    pub fn kind(&self) -> NetworkKind {
        match self.rbf_gain {
            None => NetworkKind::Mlp,
            Some(_) => NetworkKind::Rbf,
        }
    }

    /// Hidden unit i's output and slope at input `x` (p entries, bias last).
    #[inline]
    fn unit(&self, i: usize, x: &DVector<f64>) -> (f64, f64) {
        match self.rbf_gain {
            None => {
                let mut z = 0.0;
                for (j, xj) in x.iter().enumerate() {
                    z += self.w1[(i, j)] * xj;
                }
                self.activation.eval(z)
            }
            Some(gain) => {
                let mut d2 = 0.0;
                for j in 0..x.len() - 1 {
                    let d = x[j] - self.w1[(i, j)];
                    d2 += d * d;
                }
                ((-gain * d2).exp(), 0.0)
            }
        }
    }

    /// A network with `hidden` neurons and `inputs` signals (plus the bias), all weights drawn
    /// uniformly from [−range, range].
    pub fn random(
        activation: Activation,
        hidden: usize,
        inputs: usize,
        range: f64,
        rng: &mut impl Rng,
    ) -> Self {
        let mut draw = || {
            if range > 0.0 {
                rng.gen_range(-range..=range)
            } else {
                0.0
            }
        };
        let w1 = DMatrix::from_fn(hidden, inputs + 1, |_, _| draw());
        let w2 = DVector::from_fn(hidden + 1, |_, _| draw());
        Network::new(activation, w1, w2)
    }

    /// An RBF network ([`Network::rbf`]) of `hidden` units on `inputs` signals: centres
    /// placed by `how` ([`rbf_centres`]), width σ = `width`, the output weights (bias
    /// included) uniform in [−range, range], all drawn from `rng`.
    pub fn random_rbf(
        how: RbfCentres,
        hidden: usize,
        inputs: usize,
        width: f64,
        range: f64,
        rng: &mut impl Rng,
    ) -> Self {
        let centres = rbf_centres(how, hidden, inputs, rng);
        let w2 = DVector::from_fn(hidden + 1, |_, _| {
            if range > 0.0 {
                rng.gen_range(-range..=range)
            } else {
                0.0
            }
        });
        Network::rbf(centres, width, w2)
    }

    /// Number of hidden neurons n.
    pub fn hidden(&self) -> usize {
        self.a.len()
    }

    /// The input signals (X without its bias entry), to be written before [`Network::forward`].
    pub fn inputs_mut(&mut self) -> &mut [f64] {
        let p = self.x.len();
        &mut self.x.as_mut_slice()[..p - 1]
    }

    /// Forward pass (8): fills T_H and A from the current X and returns τn.
    pub fn forward(&mut self) -> f64 {
        let n = self.hidden();
        for i in 0..n {
            let (f, df) = self.unit(i, &self.x);
            self.th[i] = f;
            self.a[i] = df;
        }
        self.w2.dot(&self.th)
    }

    /// Everything a learning law needs at once: (W1, W2) writable, and X, T_H, A from the last
    /// [`Network::forward`].
    #[allow(clippy::type_complexity)]
    pub fn parts_mut(
        &mut self,
    ) -> (
        &mut DMatrix<f64>,
        &mut DVector<f64>,
        &DVector<f64>,
        &DVector<f64>,
        &DVector<f64>,
    ) {
        (&mut self.w1, &mut self.w2, &self.x, &self.th, &self.a)
    }

    /// τn(W, x) = Σ_i w2_i f(Σ_j w1_ij x_j) + w2_bias at an input `x` (p entries, bias
    /// included) other than the last forward pass's, with the current weights. Reads only:
    /// T_H and A stay those of the last [`Network::forward`].
    pub fn output_at(&self, x: &DVector<f64>) -> f64 {
        let n = self.hidden();
        let mut out = self.w2[n];
        for i in 0..n {
            out += self.w2[i] * self.unit(i, x).0;
        }
        out
    }

    /// The fraction of hidden neurons that are saturated at the last forward pass: those whose
    /// slope A_i = f'(·) is below `threshold` · B_A (for tanh, B_A = 1: f' < threshold).
    /// An RBF network has no saturation: 0.
    pub fn saturated_fraction(&self, threshold: f64) -> f64 {
        if !self.trains_hidden() {
            return 0.0;
        }
        let limit = threshold * self.activation.max_slope();
        let saturated = self.a.iter().filter(|a| **a < limit).count();
        saturated as f64 / self.hidden() as f64
    }

    /// The activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Σ_i A_i w2_i² over the hidden neurons, the factor in identity (15).
    pub fn sum_a_w2_squared(&self) -> f64 {
        (0..self.hidden())
            .map(|i| self.a[i] * self.w2[i] * self.w2[i])
            .sum()
    }

    /// The input vector X (bias last).
    pub fn x(&self) -> &DVector<f64> {
        &self.x
    }
    /// The hidden output T_H (bias last).
    pub fn hidden_output(&self) -> &DVector<f64> {
        &self.th
    }
    /// The activation slopes A_i.
    pub fn slopes(&self) -> &DVector<f64> {
        &self.a
    }
    /// W1, n × p.
    pub fn w1(&self) -> &DMatrix<f64> {
        &self.w1
    }
    /// W2, n + 1.
    pub fn w2(&self) -> &DVector<f64> {
        &self.w2
    }

    /// A copy of the weights in the summary's layout.
    pub fn weights(&self) -> NetworkWeights {
        NetworkWeights {
            w1: self
                .w1
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            w2: self.w2.iter().copied().collect(),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nalgebra::dmatrix;
    use nalgebra::dvector;

    pub(crate) fn net() -> Network {
        Network::new(
            Activation::Tanh,
            dmatrix![0.5, -0.25, 0.1; -0.3, 0.8, -0.2],
            dvector![0.7, -1.1, 0.05],
        )
    }

    #[test]
    fn forward_pass_by_hand() {
        let mut n = net();
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        let z1: f64 = 0.5 * 0.2 + (-0.25) * (-0.4) + 0.1;
        let z2: f64 = -0.3 * 0.2 + 0.8 * (-0.4) - 0.2;
        let expected = 0.7 * z1.tanh() - 1.1 * z2.tanh() + 0.05;
        assert!((n.forward() - expected).abs() < 1e-15);
        assert!((n.slopes()[0] - (1.0 - z1.tanh().powi(2))).abs() < 1e-15);
        assert_eq!(n.hidden_output()[2], 1.0);
        assert_eq!(n.x()[2], 1.0);
    }

    #[test]
    fn logistic_forward_pass_by_hand() {
        let mut n = Network::new(
            Activation::Logistic,
            dmatrix![1.0, -2.0],
            dvector![3.0, 0.5],
        );
        n.inputs_mut()[0] = 0.3;
        let z: f64 = 0.3 - 2.0;
        let f = 1.0 / (1.0 + (-z).exp());
        assert!((n.forward() - (3.0 * f + 0.5)).abs() < 1e-15);
        assert!((n.slopes()[0] - f * (1.0 - f)).abs() < 1e-15);
    }

    #[test]
    fn random_weights_are_seeded_and_in_range() {
        use rand::SeedableRng;
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let na = Network::random(Activation::Tanh, 5, 2, 0.3, &mut a);
        let nb = Network::random(Activation::Tanh, 5, 2, 0.3, &mut b);
        assert_eq!(na.weights(), nb.weights());
        assert_eq!(na.w1().shape(), (5, 3));
        assert_eq!(na.w2().len(), 6);
        assert!(na.w1().iter().chain(na.w2().iter()).all(|w| w.abs() <= 0.3));
    }

    #[test]
    fn output_at_and_saturation_by_hand() {
        let mut n = net();
        n.inputs_mut().copy_from_slice(&[0.2, -0.4]);
        let at_forward = n.forward();
        // The same input gives the forward pass's output; another one, the formula by hand.
        assert!((n.output_at(&dvector![0.2, -0.4, 1.0]) - at_forward).abs() < 1e-15);
        let x = dvector![10.0, 0.0, 1.0];
        let z1: f64 = 0.5 * 10.0 + 0.1;
        let z2: f64 = -0.3 * 10.0 - 0.2;
        let expected = 0.7 * z1.tanh() - 1.1 * z2.tanh() + 0.05;
        assert!((n.output_at(&x) - expected).abs() < 1e-15);
        // It only reads: T_H is still the forward pass's.
        assert!((n.w2().dot(n.hidden_output()) - at_forward).abs() < 1e-15);
        // At x = [10, 0]: f'(5.1) = 1.5e-4, f'(−3.2) = 6.6e-3: both below 0.01 · B_A, one
        // below 1e-3, none below 1e-4.
        n.inputs_mut().copy_from_slice(&[10.0, 0.0]);
        n.forward();
        assert_eq!(n.saturated_fraction(0.01), 1.0);
        assert_eq!(n.saturated_fraction(1e-3), 0.5);
        assert_eq!(n.saturated_fraction(1e-4), 0.0);
        // The logistic's threshold is relative to its B_A = 1/4: f'(0) = 1/4 is not saturated.
        let mut l = Network::new(Activation::Logistic, dmatrix![0.0, 0.0], dvector![1.0, 0.0]);
        l.forward();
        assert_eq!(l.saturated_fraction(0.99), 0.0);
    }
}
