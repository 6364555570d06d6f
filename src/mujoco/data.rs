//! [`Data`]: an owned `mjData` of one [`Model`], its state arrays, and the steps that read
//! MuJoCo's warning counters.

use std::ffi::c_int;
use std::ptr::NonNull;
use std::sync::Arc;

use super::error::N_WARNINGS;
use super::hooks::take_last_warning;
use super::{arrays, arrays_mut, ffi, MjError, Model, Warning};

/// One contact found by MuJoCo's collision detection (`mjContact`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The first geom's id.
    pub geom1: usize,
    /// The second geom's id.
    pub geom2: usize,
    /// Signed distance between the geoms (m): negative when they penetrate, up to the geoms'
    /// margin when they are only near.
    pub dist_m: f64,
}

/// Simulation state (`mjData`) of one [`Model`].
#[derive(Debug)]
pub struct Data {
    ptr: NonNull<ffi::mjData>,
    model: Arc<Model>,
    warnings_seen: [c_int; N_WARNINGS],
}

// SAFETY: mjData is plain memory owned by this value; MuJoCo has no thread affinity, so moving
// it to another thread is sound. It is not Sync: every mutation goes through `&mut self`.
unsafe impl Send for Data {}
impl Data {
    /// Allocates data for `model`, at the model's reference configuration.
    pub fn new(model: Arc<Model>) -> Result<Self, MjError> {
        // SAFETY: the model pointer is valid; mj_makeData returns null on failure.
        let raw = unsafe { ffi::mj_makeData(model.ptr.as_ptr()) };
        let ptr = NonNull::new(raw).ok_or(MjError::MakeData)?;
        Ok(Data {
            ptr,
            model,
            warnings_seen: [0; N_WARNINGS],
        })
    }

    /// The model this data belongs to.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The model, writable. If it is shared (another [`Data`] or the caller holds it too), it
    /// is first copied ([`Model::duplicate`]), so the change stays with this data. The copy
    /// has the same sizes, so the data stays valid for it.
    pub fn model_mut(&mut self) -> Result<&mut Model, MjError> {
        if Arc::get_mut(&mut self.model).is_none() {
            self.model = Arc::new(self.model.duplicate()?);
        }
        Arc::get_mut(&mut self.model).ok_or(MjError::MakeData)
    }

    /// The raw pointer, for the renderer's calls that take a mutable `mjData*`.
    #[cfg(feature = "render")]
    pub(super) fn as_mut_ptr(&mut self) -> *mut ffi::mjData {
        self.ptr.as_ptr()
    }

    fn raw(&self) -> &ffi::mjData {
        // SAFETY: `ptr` is valid and owned by `self`.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut ffi::mjData {
        // SAFETY: `ptr` is valid and owned by `self`; `&mut self` makes the borrow exclusive.
        unsafe { self.ptr.as_mut() }
    }

    fn m(&self) -> *const ffi::mjModel {
        self.model.ptr.as_ptr()
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.raw().time
    }
    /// Sets the simulated time (to restore a snapshot).
    pub fn set_time_s(&mut self, t_s: f64) {
        // SAFETY: `ptr` is valid and owned by `self`; `&mut self` makes the write exclusive.
        unsafe { self.ptr.as_mut().time = t_s };
    }

    /// Resets the state to the model's reference configuration and clears the warning counters.
    pub fn reset(&mut self) {
        // SAFETY: model and data pointers are valid and belong together.
        unsafe { ffi::mj_resetData(self.m(), self.ptr.as_ptr()) };
        self.warnings_seen = [0; N_WARNINGS];
    }

    /// One physics step (`mj_step`). Fails if MuJoCo raised any warning during the step; the
    /// engine may then have reset the state, which the caller must not take for a result.
    pub fn step(&mut self) -> Result<(), MjError> {
        let time_s = self.time_s();
        // SAFETY: model and data pointers are valid and belong together.
        unsafe { ffi::mj_step(self.m(), self.ptr.as_ptr()) };
        self.check_warnings(time_s)
    }

    /// Forward dynamics at the current state (`mj_forward`): fills qacc, qfrc_bias, qM.
    pub fn forward(&mut self) -> Result<(), MjError> {
        let time_s = self.time_s();
        // SAFETY: model and data pointers are valid and belong together.
        unsafe { ffi::mj_forward(self.m(), self.ptr.as_ptr()) };
        self.check_warnings(time_s)
    }

    /// Inverse dynamics at the current qpos, qvel, qacc (`mj_inverse`): fills qfrc_inverse.
    pub fn inverse(&mut self) -> Result<(), MjError> {
        let time_s = self.time_s();
        // SAFETY: model and data pointers are valid and belong together.
        unsafe { ffi::mj_inverse(self.m(), self.ptr.as_ptr()) };
        self.check_warnings(time_s)
    }

    /// The position stage of forward dynamics (`mj_fwdPosition`) at the current `qpos`:
    /// kinematics, composite inertias and MuJoCo's collision detection, so that
    /// [`Data::ncon`] and [`Data::contact`] read the contacts of this pose (none when the
    /// model disables contacts or the constraint solver). Fails if MuJoCo raised a warning
    /// (e.g. more contacts than `nconmax`).
    pub fn fwd_position(&mut self) -> Result<(), MjError> {
        let time_s = self.time_s();
        // SAFETY: model and data pointers are valid and belong together.
        unsafe { ffi::mj_fwdPosition(self.m(), self.ptr.as_ptr()) };
        self.check_warnings(time_s)
    }

    /// Number of contacts MuJoCo's collision detection found (`ncon`), valid after
    /// [`Data::fwd_position`], [`Data::forward`] or [`Data::step`].
    pub fn ncon(&self) -> usize {
        super::count(self.raw().ncon)
    }

    /// Contact `i` of the last collision detection, `None` when `i >= ncon`.
    pub fn contact(&self, i: usize) -> Option<Contact> {
        if i >= self.ncon() {
            return None;
        }
        // SAFETY: MuJoCo keeps `contact` allocated for nconmax entries with the data and
        // writes its first `ncon` of them in the collision stage; `i < ncon`, and `&self`
        // excludes a concurrent step.
        let c = unsafe { &*self.raw().contact.add(i) };
        Some(Contact {
            geom1: super::count(c.geom1),
            geom2: super::count(c.geom2),
            dist_m: c.dist,
        })
    }

    /// Dense joint-space inertia matrix (`mj_fullM`), row-major nv × nv, into `dst`.
    /// Valid after [`Data::forward`] or [`Data::inverse`].
    ///
    /// # Panics
    /// If `dst.len() != nv * nv` (a programming error, not a user input).
    pub fn full_mass_matrix(&self, dst: &mut [f64]) {
        let nv = self.model.nv();
        assert_eq!(
            dst.len(),
            nv * nv,
            "full_mass_matrix: dst must hold nv*nv values"
        );
        // SAFETY: dst holds nv*nv writable values; qM is the data's sparse inertia.
        unsafe { ffi::mj_fullM(self.m(), dst.as_mut_ptr(), self.raw().qM) };
    }

    fn check_warnings(&mut self, time_s: f64) -> Result<(), MjError> {
        let stats = &self.raw().warning;
        for (i, kind) in Warning::ALL.iter().enumerate() {
            let number = stats[i].number;
            if number != self.warnings_seen[i] {
                let info = stats[i].lastinfo;
                self.warnings_seen[i] = number;
                return Err(MjError::Warning {
                    kind: *kind,
                    info,
                    time_s,
                    message: take_last_warning(),
                });
            }
        }
        Ok(())
    }
}

arrays! {
    impl Data {
        /// Joint positions.
        fn qpos -> [f64; model.nq] = qpos;
        /// Joint velocities.
        fn qvel -> [f64; model.nv] = qvel;
        /// Joint accelerations (input of `mj_inverse`, output of `mj_forward`).
        fn qacc -> [f64; model.nv] = qacc;
        /// Actuator controls.
        fn ctrl -> [f64; model.nu] = ctrl;
        /// Generalized forces applied directly to the dofs.
        fn qfrc_applied -> [f64; model.nv] = qfrc_applied;
        /// The constraint solver's warm start, part of the state a step depends on.
        fn qacc_warmstart -> [f64; model.nv] = qacc_warmstart;
        /// Bias forces C(q, q̇) q̇ + G(q), valid after [`Data::forward`] or [`Data::inverse`].
        fn qfrc_bias -> [f64; model.nv] = qfrc_bias;
        /// Generalized force that produces `qacc`, valid after [`Data::inverse`].
        fn qfrc_inverse -> [f64; model.nv] = qfrc_inverse;
        /// Passive forces (springs, damping, fluid), valid after [`Data::forward`] or
        /// [`Data::inverse`].
        fn qfrc_passive -> [f64; model.nv] = qfrc_passive;
        /// Constraint forces in joint space (friction loss, limits, contacts), valid after
        /// [`Data::forward`].
        fn qfrc_constraint -> [f64; model.nv] = qfrc_constraint;
        /// Actuator forces in joint space, valid after [`Data::forward`].
        fn qfrc_actuator -> [f64; model.nv] = qfrc_actuator;
        /// Cartesian position of each body's frame (m; body 0 is the world), valid after
        /// [`Data::forward`].
        fn xpos -> [[f64; 3]; model.nbody] = xpos;
        /// Cartesian position of each body's centre of mass (m), valid after
        /// [`Data::forward`].
        fn xipos -> [[f64; 3]; model.nbody] = xipos;
        /// Cartesian position of each geom (m), valid after [`Data::forward`].
        fn geom_xpos -> [[f64; 3]; model.ngeom] = geom_xpos;
    }
}

arrays_mut! {
    impl Data {
        /// Joint positions, writable.
        fn qpos_mut -> [f64; model.nq] = qpos;
        /// Joint velocities, writable.
        fn qvel_mut -> [f64; model.nv] = qvel;
        /// Joint accelerations, writable (set before [`Data::inverse`]).
        fn qacc_mut -> [f64; model.nv] = qacc;
        /// Actuator controls, writable.
        fn ctrl_mut -> [f64; model.nu] = ctrl;
        /// Generalized forces applied directly to the dofs (disturbances), writable.
        fn qfrc_applied_mut -> [f64; model.nv] = qfrc_applied;
        /// The warm start, writable (to restore a snapshot).
        fn qacc_warmstart_mut -> [f64; model.nv] = qacc_warmstart;
    }
}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from mj_makeData, is owned by `self` and freed only here; the
        // model it was made for is still alive through `self.model`.
        unsafe { ffi::mj_deleteData(self.ptr.as_ptr()) }
    }
}
