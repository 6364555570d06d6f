//! A payload on a link, in the engine's model: its mass and rotational inertia change at a given
//! time (or from the start), and nothing is told to the controller.

use super::Scenario;
use crate::plant::{Plant, PlantError};

/// What a payload adds to the body a joint moves: the four numbers every model's
/// `add_payload` takes ([`crate::plant::Plant::add_payload`],
/// [`crate::dynamics::Dynamics::add_payload`]). The body's mass becomes m + `mass_kg` (at its
/// centre of mass) and its rotational inertia about the centre of mass
/// `inertia_factor` · I + `inertia_iso_kgm2` · 1.
///
/// ```
/// use smfel::scenario::payload::PayloadSpec;
///
/// // 2 kg on a 4 kg distal link (joint 2), shaped like the link: I · (4 + 2)/4.
/// let spec = PayloadSpec::like_the_link(1, 2.0, 4.0);
/// assert_eq!(spec.inertia_factor, 1.5);
/// assert_eq!(spec.inertia_iso_kgm2, 0.0);
/// // A point-like payload: the inertia grows by a given amount about every axis.
/// let point = PayloadSpec::isotropic(1, 2.0, 0.01);
/// assert_eq!((point.inertia_factor, point.inertia_iso_kgm2), (1.0, 0.01));
/// assert!(PayloadSpec::nothing(1).is_nothing());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadSpec {
    /// The joint whose moving body takes the payload (index, joint 1 = 0).
    pub joint: usize,
    /// Added mass (kg), at the body's centre of mass.
    pub mass_kg: f64,
    /// The body's rotational inertia becomes `inertia_factor` · I + `inertia_iso_kgm2` · 1.
    pub inertia_factor: f64,
    /// See `inertia_factor` (kg m²).
    pub inertia_iso_kgm2: f64,
}

impl PayloadSpec {
    /// `mass_kg` on the body of `joint` (of mass `link_mass_kg`), shaped like the body: its
    /// inertia grows with its mass, I · (m + Δm)/m (`scenario.payload.inertia_kgm2` absent).
    pub fn like_the_link(joint: usize, mass_kg: f64, link_mass_kg: f64) -> Self {
        PayloadSpec {
            joint,
            mass_kg,
            inertia_factor: (link_mass_kg + mass_kg) / link_mass_kg,
            inertia_iso_kgm2: 0.0,
        }
    }

    /// `mass_kg` on the body of `joint` with `inertia_kgm2` added about every axis through the
    /// centre of mass (`scenario.payload.inertia_kgm2` given).
    pub fn isotropic(joint: usize, mass_kg: f64, inertia_kgm2: f64) -> Self {
        PayloadSpec {
            joint,
            mass_kg,
            inertia_factor: 1.0,
            inertia_iso_kgm2: inertia_kgm2,
        }
    }

    /// A payload that changes nothing (no mass, the inertia as it is) on the body of `joint`:
    /// for finding out, before a run, whether a plant can take a payload at all.
    pub fn nothing(joint: usize) -> Self {
        Self::isotropic(joint, 0.0, 0.0)
    }

    /// Whether it changes nothing.
    pub fn is_nothing(&self) -> bool {
        self.mass_kg == 0.0 && self.inertia_factor == 1.0 && self.inertia_iso_kgm2 == 0.0
    }
}

/// `[scenario.payload]` bound to an arm: a [`PayloadSpec`] and its arrival time.
///
/// It dereferences to its [`PayloadSpec`], so `payload.joint` and `payload.mass_kg` read as
/// they did when they were fields of their own.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// What it adds, and where.
    pub spec: PayloadSpec,
    /// Arrival time (s); 0: from the start.
    pub at_s: f64,
    applied: bool,
}

impl std::ops::Deref for Payload {
    type Target = PayloadSpec;
    fn deref(&self) -> &PayloadSpec {
        &self.spec
    }
}

impl Payload {
    /// A payload `spec` arriving at `at_s`, not yet applied.
    pub fn at(spec: PayloadSpec, at_s: f64) -> Self {
        Payload {
            spec,
            at_s,
            applied: false,
        }
    }

    /// [`Payload::at`] from the four numbers of a [`PayloadSpec`].
    pub fn new(
        joint: usize,
        mass_kg: f64,
        inertia_factor: f64,
        inertia_iso_kgm2: f64,
        at_s: f64,
    ) -> Self {
        let spec = PayloadSpec {
            joint,
            mass_kg,
            inertia_factor,
            inertia_iso_kgm2,
        };
        Self::at(spec, at_s)
    }

    /// Whether it has been put on the plant.
    pub fn applied(&self) -> bool {
        self.applied
    }

    /// Puts it on the plant now.
    pub fn apply(&mut self, plant: &mut dyn Plant) -> Result<(), PlantError> {
        let s = &self.spec;
        plant.add_payload(s.joint, s.mass_kg, s.inertia_factor, s.inertia_iso_kgm2)?;
        self.applied = true;
        Ok(())
    }
}

impl Scenario for Payload {
    /// Puts the payload on the plant before the first physics step of the control step that
    /// starts at t ≥ `at_s`.
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        if !self.applied && t_s + 1e-9 >= self.at_s {
            self.apply(plant)?;
        }
        Ok(())
    }
}
