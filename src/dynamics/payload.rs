//! A payload on a body, as the models take it: the scenario `[scenario.payload]` puts it on the
//! engine's model, computed torque's `informed` on its belief.

/// What a payload adds to the body a joint moves, as every model's `add_payload` takes it
/// ([`crate::plant::Plant::add_payload`], [`crate::dynamics::Dynamics::add_payload`]). The body's mass becomes m + `mass_kg` (at its
/// centre of mass) and its rotational inertia about the centre of mass
/// `inertia_factor` · I + `inertia_iso_kgm2` · 1.
///
/// ```
/// use smfel::dynamics::payload::PayloadSpec;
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
