//! A user-written controller in the library's experiment: a PD with gravity compensation from
//! the analytic model, registered by name, then run like a built-in one; it gets the trajectory
//! log, the summary with the paper's claims, the figures and the PD-alone baseline.
//!
//! ```sh
//! cargo run --release --example custom_controller -- models/three_link.xml
//! ```
//!
//! A controller implements [`Controller`]: it reads the measured state and the reference from a
//! [`ControlInput`] and writes its torque (and any named channels) into a [`ControlOutput`]. It
//! never touches the engine. Registered, its name works in `sim.controller`, in a sweep over
//! `sim.controller` and in a compare study; [`experiment::run_controller`] runs an instance
//! without registering it.

use std::sync::atomic::AtomicBool;

use smfel::config::registry::{self, Entry};
use smfel::control::any::AnyController;
use smfel::control::{ControlInput, ControlOutput, Controller};
use smfel::dynamics::Dynamics;
use smfel::experiment::{self, analytic_model, RunOptions};
use smfel::nalgebra::DVector;

/// τ = kD ė + kP e + Ĝ(q): PD plus the gravity torque of a model of the arm.
#[derive(Debug)]
struct PdGravity<D> {
    kp: DVector<f64>,
    kd: DVector<f64>,
    model: D,
    gravity: Vec<f64>,
    zeros: Vec<f64>,
}

impl<D: Dynamics> Controller for PdGravity<D> {
    fn name(&self) -> &'static str {
        "pd_gravity"
    }
    fn dof(&self) -> usize {
        self.kp.len()
    }
    // One extra channel per joint, logged as gravity1..N.
    fn channels(&self) -> &'static [&'static str] {
        &["gravity"]
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        // G(q) = the bias at zero velocity; no allocation: the buffers were sized once.
        self.model
            .bias(input.q.as_slice(), &self.zeros, &mut self.gravity);
        for j in 0..self.kp.len() {
            out.tau[j] = self.kd[j] * input.de[j] + self.kp[j] * input.e[j] + self.gravity[j];
            out.channel_mut(0)[j] = self.gravity[j];
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The factory builds it from the config's values for the arm (`[pd]` gains) and the model.
    registry::register(Entry::new(
        "pd_gravity",
        "PD + the analytic model's gravity torque",
        |_, bound, model| {
            let n = bound.pd.kp.len();
            Ok(AnyController::custom(PdGravity {
                kp: bound.pd.kp.clone(),
                kd: bound.pd.kd.clone(),
                model: analytic_model(model)?,
                gravity: vec![0.0; n],
                zeros: vec![0.0; n],
            }))
        },
    ))?;
    let model = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "models/three_link.xml".into());
    let sets = [
        "sim.controller=pd_gravity".into(),
        "sim.duration_s=3".into(),
    ];
    let out = std::env::temp_dir().join("smfel-custom-controller");
    let mut opts = RunOptions::for_model(&model, None, &sets, &out)?;
    opts.force = true;
    let report = experiment::run(&opts, &AtomicBool::new(false), &mut ())?;
    for c in &report.summary.claims {
        let pass = c.pass.map_or("n/a", |p| if p { "holds" } else { "fails" });
        println!("joint {}: {}: {} ({pass})", c.joint, c.claim, c.this_run);
    }
    if let Some(b) = &report.summary.baseline {
        println!(
            "PD alone on the same run: {:?}",
            b.metrics[0].rms_e_after_rad
        );
    }
    println!("results in {}", out.display());
    Ok(())
}
