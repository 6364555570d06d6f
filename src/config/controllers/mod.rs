//! The built-in controllers as the registry knows them, one file each: its name, its one-line
//! description, the config table it reads (a [`crate::config::Table`] in its `control/` file)
//! and its factory. The algorithms live in [`crate::control`], which knows nothing of configs;
//! a file here is what binds one of them to a config.
//!
//! Adding a controller to the crate is one file here (the controller, its table and its
//! `entry()`, or only the entry when the controller lives in `control/`) and its name in the
//! list below; a user's crate registers its entry with [`super::registry::register`] instead.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::registry::Entry;
use super::{Bound, Config};
use crate::control::fel::any_law::AnyLaw;
use crate::control::fel::network::{Network, NetworkKind};
use crate::control::fel::{Fel, Scheduled};

/// Declares the files and the list of the built-in entries, in table order.
macro_rules! builtins {
    ($($name:ident),* $(,)?) => {
        $(pub mod $name;)*

        /// The built-in controllers' entries, in their table order.
        pub(crate) fn builtins() -> Vec<Entry> {
            vec![$($name::entry()),*]
        }
    };
}

builtins![
    smfel,
    pd,
    computed_torque,
    integrator,
    pid,
    smc,
    fel_gradient,
];

/// A feedback-error-learning controller of `config` with one law per joint: the `[pd]` gains,
/// the networks of `[nn]` (initial weights drawn from `nn.seed`, joint 1 first), diagnostics
/// when `[log]` asks for them, frozen after `nn.freeze_after_s` if given and over the phases
/// with `learn = false` ([`Config::learning_schedule`]). What a learning law's entry builds
/// around its laws.
pub fn fel(config: &Config, bound: &Bound, mut laws: Vec<AnyLaw>) -> Fel<AnyLaw> {
    let nn = &config.nn;
    let mut rng = ChaCha8Rng::seed_from_u64(nn.seed);
    // The networks' inputs, whole-arm ones expanded and scaled by the reference's range.
    let inputs = bound.reference.input_map(&nn.inputs, &nn.input_scale);
    let mut nets: Vec<Network> = (0..laws.len())
        .map(|_| match nn.network {
            NetworkKind::Mlp => Network::random(
                nn.activation,
                nn.hidden,
                inputs.len(),
                nn.init_range,
                &mut rng,
            ),
            NetworkKind::Rbf => Network::random_rbf(
                nn.rbf_centres.unwrap_or_default(),
                nn.hidden,
                inputs.len(),
                nn.rbf_width.unwrap_or(super::DEFAULT_RBF_WIDTH),
                nn.init_range,
                &mut rng,
            ),
        })
        .collect();
    scale_output_layers(config, &mut laws, &mut nets);
    let mut fel = Fel::new(bound.pd.clone(), laws, nn.inputs.clone(), nets).with_inputs(inputs);
    if nn.shared_hidden {
        fel = fel.with_shared_hidden();
    }
    if config.log.network || config.log.seconds {
        fel = fel.with_diagnostics();
    }
    // Frozen from nn.freeze_after_s and over the phases with learn = false.
    fel.with_schedule(config.learning_schedule())
}

/// The design's output layer per joint ([`crate::config::design`]), when
/// `nn.robust.sigma_w2_radius` or `projection_b_w2` is `"auto"`: the initial w2 (bias
/// included) times s_j, and the `"auto"` radius and bound of joint j's law. A no-op otherwise.
fn scale_output_layers(config: &Config, laws: &mut [AnyLaw], nets: &mut [Network]) {
    let Some(design) = config
        .design
        .as_ref()
        .filter(|d| super::design::scales_output(&d.auto))
    else {
        return;
    };
    let is = |key: &str| design.auto.iter().any(|a| a == key);
    let (sigma, projection) = (
        is("nn.robust.sigma_w2_radius"),
        is("nn.robust.projection_b_w2"),
    );
    for ((joint, law), net) in design.joints.iter().zip(laws).zip(nets) {
        let (_, w2, ..) = net.parts_mut();
        *w2 *= joint.output_scale;
        if let AnyLaw::SlidingMode(robust) = law {
            if let (true, Some(s)) = (sigma, robust.sigma.as_mut()) {
                s.w2_radius = joint.sigma_w2_radius;
            }
            if let (true, Some(p)) = (projection, robust.projection.as_mut()) {
                p.b_w2 = joint.projection_b_w2;
            }
        }
    }
}
