//! Which types of the MuJoCo wrapper cross threads (compile-time), and plants on two threads
//! at once that share no state.

use std::sync::{Arc, Barrier};

use static_assertions::{assert_impl_all, assert_not_impl_any};

use smfel::mujoco::{Data, Model};
use smfel::plant::{AnalyticPlant, MujocoPlant};

// A model is immutable after loading: it can be shared.
assert_impl_all!(Model: Send, Sync);
// Data is mutated by every step: it may move to another thread, never be shared.
assert_impl_all!(Data: Send);
assert_not_impl_any!(Data: Sync, Clone);
assert_not_impl_any!(Model: Clone);
assert_impl_all!(MujocoPlant: Send);
assert_not_impl_any!(MujocoPlant: Sync);
assert_impl_all!(AnalyticPlant<smfel::experiment::AnalyticModel>: Send, Sync);

/// Steps a plant of `model` 200 times under `torque`, waiting at `barrier` (if any) before
/// each step; its final (q, q̇).
fn drive(model: Arc<Model>, torque: [f64; 2], barrier: Option<Arc<Barrier>>) -> Vec<f64> {
    use smfel::plant::Plant;
    let robot = Arc::new(smfel::robot::Robot::from_model(&model).unwrap());
    let mut plant = MujocoPlant::new(model, robot).unwrap();
    plant.set_torque(&torque);
    for _ in 0..200 {
        if let Some(b) = &barrier {
            b.wait();
        }
        plant.step().unwrap();
    }
    plant.q().iter().chain(plant.dq()).copied().collect()
}

#[test]
fn plants_stepping_in_lockstep_on_two_threads_share_no_state() {
    // Two plants of one shared model, each with its own torque, step on two threads at the
    // same time (a barrier before every step): each ends bit for bit where it ends run alone.
    // A shared mjData, scratch buffer or global of the wrapper would mix them.
    let model = Arc::new(
        Model::from_xml(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml")).unwrap(),
    );
    let torques = [[1.0, 0.0], [-3.0, 2.0]];
    let alone: Vec<_> = torques
        .iter()
        .map(|t| drive(Arc::clone(&model), *t, None))
        .collect();
    assert_ne!(alone[0], alone[1]);
    let barrier = Arc::new(Barrier::new(torques.len()));
    let handles: Vec<_> = torques
        .iter()
        .map(|&t| {
            let (model, barrier) = (Arc::clone(&model), Arc::clone(&barrier));
            std::thread::spawn(move || drive(model, t, Some(barrier)))
        })
        .collect();
    let together: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(together, alone);
}
