//! [`Model`]: an owned, compiled `mjModel`, its sizes, names and arrays.

use std::ffi::{c_char, c_int, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use super::hooks::init;
use super::{arrays, arrays_mut, count, ffi, slice, MjError};

/// Size of the error buffer handed to `mj_loadXML` (MuJoCo's own sample uses 1000).
const ERROR_BUF_LEN: usize = 1000;

/// Joint types (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Free joint (7 qpos).
    Free,
    /// Ball joint (4 qpos).
    Ball,
    /// Prismatic joint.
    Slide,
    /// Revolute joint.
    Hinge,
}

impl std::fmt::Display for JointType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            JointType::Free => "free",
            JointType::Ball => "ball",
            JointType::Slide => "slide",
            JointType::Hinge => "hinge",
        })
    }
}

/// MuJoCo's disable flags (`mjtDisableBit`) that matter to the analytic model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DisableFlag {
    /// The whole constraint solver (`mjDSBL_CONSTRAINT`).
    Constraint,
    /// Equality constraints (`mjDSBL_EQUALITY`).
    Equality,
    /// Joint and tendon friction loss (`mjDSBL_FRICTIONLOSS`).
    Frictionloss,
    /// Joint and tendon limits (`mjDSBL_LIMIT`).
    Limit,
    /// Contacts (`mjDSBL_CONTACT`).
    Contact,
    /// Passive forces: springs, damping, fluid (`mjDSBL_PASSIVE`).
    Passive,
    /// Gravity (`mjDSBL_GRAVITY`).
    Gravity,
    /// Clamping of controls to their range (`mjDSBL_CLAMPCTRL`).
    Clampctrl,
    /// Actuation forces (`mjDSBL_ACTUATION`).
    Actuation,
    /// The parent–child contact filter (`mjDSBL_FILTERPARENT`): set, a body may collide with
    /// its (weld) parent; clear (MuJoCo's default), it may not.
    Filterparent,
}

impl DisableFlag {
    fn bit(self) -> c_int {
        (match self {
            DisableFlag::Constraint => ffi::mjDSBL_CONSTRAINT,
            DisableFlag::Equality => ffi::mjDSBL_EQUALITY,
            DisableFlag::Frictionloss => ffi::mjDSBL_FRICTIONLOSS,
            DisableFlag::Limit => ffi::mjDSBL_LIMIT,
            DisableFlag::Contact => ffi::mjDSBL_CONTACT,
            DisableFlag::Passive => ffi::mjDSBL_PASSIVE,
            DisableFlag::Gravity => ffi::mjDSBL_GRAVITY,
            DisableFlag::Clampctrl => ffi::mjDSBL_CLAMPCTRL,
            DisableFlag::Actuation => ffi::mjDSBL_ACTUATION,
            DisableFlag::Filterparent => ffi::mjDSBL_FILTERPARENT,
        }) as c_int
    }
}

/// A compiled MuJoCo model (`mjModel`), immutable once loaded.
#[derive(Debug)]
pub struct Model {
    pub(super) ptr: NonNull<ffi::mjModel>,
    path: PathBuf,
}

// SAFETY: the wrapper mutates the mjModel only through `&mut self` (the scenario mutators:
// masses, inertias, damping, friction loss), which the borrow checker makes exclusive, and
// MuJoCo only reads a model through `const mjModel*` during simulation, so it can be sent and
// shared across threads.
unsafe impl Send for Model {}
// SAFETY: every `&self` method only reads the mjModel, and MuJoCo reads a model through
// `const mjModel*` only, so shared references on several threads never race; writes need
// `&mut self`, which excludes every shared reference.
unsafe impl Sync for Model {}

impl Model {
    /// Loads and compiles an MJCF file.
    pub fn from_xml(path: impl AsRef<Path>) -> Result<Self, MjError> {
        let path = path.as_ref();
        let load_err = |reason: String| MjError::Load {
            path: path.to_path_buf(),
            reason,
        };
        init()?;
        // Read it ourselves first: the OS's words for a missing or unreadable file are clearer
        // than MuJoCo's, and a directory is caught here too.
        match std::fs::metadata(path) {
            Ok(meta) if meta.is_dir() => {
                return Err(load_err("is a directory, not a model file".into()))
            }
            // A FIFO would block the open below forever, a device never end: refused before
            // either is opened.
            Ok(meta) if !meta.is_file() => {
                return Err(load_err(
                    "not a regular file (a FIFO, a device or a socket); a model is an MJCF file"
                        .into(),
                ))
            }
            Ok(_) => {}
            Err(e) => {
                let hint = nearest_model(path)
                    .map(|p| format!("; did you mean {}?", p.display()))
                    .unwrap_or_default();
                return Err(load_err(format!("cannot open model file: {e}{hint}")));
            }
        }
        if let Err(e) = std::fs::File::open(path) {
            return Err(load_err(format!("cannot open model file: {e}")));
        }
        let c_path = CString::new(path.as_os_str().as_encoded_bytes())
            .map_err(|_| load_err("path contains a NUL byte".into()))?;
        let mut error = [0 as c_char; ERROR_BUF_LEN];
        // SAFETY: `c_path` is NUL-terminated; a null VFS means the OS file system; `error` is a
        // writable buffer of the length passed, which MuJoCo NUL-terminates.
        let raw = unsafe {
            ffi::mj_loadXML(
                c_path.as_ptr(),
                std::ptr::null(),
                error.as_mut_ptr(),
                ERROR_BUF_LEN as c_int,
            )
        };
        match NonNull::new(raw) {
            Some(ptr) => Ok(Model {
                ptr,
                path: path.to_path_buf(),
            }),
            None => {
                // SAFETY: MuJoCo wrote a NUL-terminated string into `error` (or left it zeroed).
                let msg = unsafe { CStr::from_ptr(error.as_ptr()) }.to_string_lossy();
                let msg = msg.split_whitespace().collect::<Vec<_>>().join(" ");
                let msg = if msg.is_empty() {
                    "MuJoCo could not load the model".to_string()
                } else {
                    msg
                };
                Err(load_err(explain_load_error(&msg)))
            }
        }
    }

    /// The file the model was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub(super) fn raw(&self) -> &ffi::mjModel {
        // SAFETY: `ptr` is a valid model owned by `self` for its whole lifetime.
        unsafe { self.ptr.as_ref() }
    }

    /// Physics timestep `opt.timestep` (s).
    pub fn timestep_s(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// The free camera's vertical field of view `vis.global.fovy` (degrees).
    pub fn fovy_deg(&self) -> f64 {
        f64::from(self.raw().vis.global.fovy)
    }

    /// Gravity `opt.gravity` (m/s²).
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }
    /// Whether the integrator is RK4 (`mjINT_RK4`).
    pub fn integrator_is_rk4(&self) -> bool {
        self.raw().opt.integrator == ffi::mjINT_RK4 as c_int
    }
    /// Integrator name.
    pub fn integrator_name(&self) -> &'static str {
        match self.raw().opt.integrator {
            i if i == ffi::mjINT_EULER as c_int => "Euler",
            i if i == ffi::mjINT_RK4 as c_int => "RK4",
            i if i == ffi::mjINT_IMPLICIT as c_int => "implicit",
            _ => "unknown",
        }
    }

    /// Type of joint `j`.
    pub fn jnt_type(&self, j: usize) -> Option<JointType> {
        // SAFETY: jnt_type holds njnt values.
        let types = unsafe { slice(self.raw().jnt_type, self.njnt()) };
        match *types.get(j)? {
            t if t == ffi::mjJNT_FREE as c_int => Some(JointType::Free),
            t if t == ffi::mjJNT_BALL as c_int => Some(JointType::Ball),
            t if t == ffi::mjJNT_SLIDE as c_int => Some(JointType::Slide),
            t if t == ffi::mjJNT_HINGE as c_int => Some(JointType::Hinge),
            _ => None,
        }
    }
    /// Whether actuator `a` is a direct torque motor on joint `joint` with gear `gear[0]`
    /// (transmission = joint, gain = fixed 1, no bias, no activation dynamics), and its gear.
    pub fn actuator_motor(&self, a: usize) -> Option<(usize, f64, bool)> {
        if a >= self.nu() {
            return None;
        }
        let motor = self.actuator_trntype()[a] == Self::TRN_JOINT
            && self.actuator_dyntype()[a] == Self::DYN_NONE
            && self.actuator_gaintype()[a] == Self::GAIN_FIXED
            && self.actuator_biastype()[a] == Self::BIAS_NONE
            && self.actuator_gainprm()[a][0] == 1.0;
        if motor {
            Some((
                count(self.actuator_trnid()[a][0]),
                self.actuator_gear()[a][0],
                self.actuator_ctrllimited()[a] != 0,
            ))
        } else {
            None
        }
    }

    // ---- Serial-chain accessors (robot.rs): sizes, names, options, joints, geoms, actuators.

    /// A name from MuJoCo's `names` buffer at byte offset `adr` (empty when out of range or
    /// unnamed; MuJoCo stores unnamed elements as the empty string).
    fn name_at(&self, adr: Option<&c_int>) -> &str {
        let m = self.raw();
        let nnames = count(m.nnames);
        // SAFETY: `names` holds nnames chars owned by the model, each name NUL-terminated.
        let bytes: &[u8] = unsafe { slice(m.names.cast::<u8>(), nnames) };
        let start = match adr.map(|a| count(*a)) {
            Some(start) if start < bytes.len() => start,
            _ => return "",
        };
        let rest = &bytes[start..];
        let end = rest.iter().position(|b| *b == 0).unwrap_or(rest.len());
        std::str::from_utf8(&rest[..end]).unwrap_or("")
    }

    /// Whether `flag` is set in `opt.disableflags`.
    pub fn disabled(&self, flag: DisableFlag) -> bool {
        self.raw().opt.disableflags & flag.bit() != 0
    }
    /// Sets (or clears) `flag` in `opt.disableflags`. `&mut self`: only while the model is not
    /// yet shared with a [`Data`](super::Data) (each holds an `Arc` of its model).
    pub fn set_disabled(&mut self, flag: DisableFlag, disabled: bool) {
        // SAFETY: `ptr` is a valid model owned by `self`, and `&mut self` excludes every other
        // access to it, including a step of a `Data` (which would hold an `Arc` of it).
        let opt = unsafe { &mut self.ptr.as_mut().opt };
        if disabled {
            opt.disableflags |= flag.bit();
        } else {
            opt.disableflags &= !flag.bit();
        }
    }
    /// Whether the model can produce a constraint: an equality, a tendon, a limited joint, a
    /// joint with friction loss, or a contact (contacts enabled and a contact pair or a geom
    /// with a non-zero `contype` or `conaffinity`). Without any, the constraint solver has
    /// nothing to do and `DisableFlag::Constraint` changes no number of a step.
    pub fn may_have_constraints(&self) -> bool {
        let contacts = !self.disabled(DisableFlag::Contact)
            && (self.npair() > 0
                || self.geom_contype().iter().any(|&c| c != 0)
                || self.geom_conaffinity().iter().any(|&c| c != 0));
        self.neq() > 0
            || self.ntendon() > 0
            || self.jnt_limited().iter().any(|&l| l != 0)
            || self.dof_frictionloss().iter().any(|&f| f != 0.0)
            || contacts
    }
    /// Viscosity of the medium `opt.viscosity` (Pa s); non-zero enables fluid forces.
    pub fn viscosity(&self) -> f64 {
        self.raw().opt.viscosity
    }
    /// Density of the medium `opt.density` (kg/m³); non-zero enables fluid forces.
    pub fn density(&self) -> f64 {
        self.raw().opt.density
    }

    /// A deep copy (`mj_copyModel`): the same compiled model, owned separately, so that one run
    /// may change its masses or friction without touching another's.
    pub fn duplicate(&self) -> Result<Model, MjError> {
        // SAFETY: a null destination asks MuJoCo to allocate the copy; the source is a valid
        // model owned by `self`, only read. The copy is freed by its own `Drop`.
        let raw = unsafe { ffi::mj_copyModel(std::ptr::null_mut(), self.ptr.as_ptr()) };
        let ptr = NonNull::new(raw).ok_or_else(|| MjError::Load {
            path: self.path.clone(),
            reason: "mj_copyModel failed to allocate a copy of the model".into(),
        })?;
        Ok(Model {
            ptr,
            path: self.path.clone(),
        })
    }

    pub(super) fn raw_mut(&mut self) -> &mut ffi::mjModel {
        // SAFETY: `ptr` is a valid model owned by `self`; `&mut self` makes the borrow exclusive.
        unsafe { self.ptr.as_mut() }
    }

    /// `mjTRN_JOINT`: the actuator drives a joint.
    pub const TRN_JOINT: i32 = ffi::mjTRN_JOINT as i32;
    /// `mjDYN_NONE`: no activation dynamics, ctrl is the force.
    pub const DYN_NONE: i32 = ffi::mjDYN_NONE as i32;
    /// `mjGAIN_FIXED`: force = gainprm\[0\] · ctrl.
    pub const GAIN_FIXED: i32 = ffi::mjGAIN_FIXED as i32;
    /// `mjBIAS_NONE`: no bias force.
    pub const BIAS_NONE: i32 = ffi::mjBIAS_NONE as i32;
}

/// The `.xml` file beside `path` (in its folder, or in the current one) whose name is nearest
/// to `path`'s, if one is near enough to be a likely typo (normalised Damerau–Levenshtein
/// similarity at least 0.7 on the file names).
pub fn nearest_model(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?.to_string_lossy().into_owned();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut best: Option<(f64, PathBuf)> = None;
    for entry in std::fs::read_dir(&dir).ok()?.flatten().take(10_000) {
        let file = entry.file_name().to_string_lossy().into_owned();
        if !file.ends_with(".xml") {
            continue;
        }
        let score = strsim::normalized_damerau_levenshtein(&name, &file);
        if best.as_ref().is_none_or(|(b, _)| score > *b) {
            best = Some((score, path.with_file_name(&file)));
        }
    }
    best.filter(|(s, _)| *s >= 0.7).map(|(_, p)| p)
}

/// MJCF attributes and elements of MuJoCo releases after 2.2.2, with what to write for 2.2.2
/// instead: the attribute or element name, then the advice.
pub const NEWER_MJCF: &[(&str, &str)] = &[
    (
        "nativeccd",
        "remove it: 2.2.2 always uses its libccd collision",
    ),
    (
        "multiccd",
        "remove it: 2.2.2 finds one contact per convex pair",
    ),
    (
        "eulerdamp",
        "remove it: 2.2.2's Euler integrator always treats damping implicitly",
    ),
    ("island", "remove it: 2.2.2 solves all constraints together"),
    ("sdf_iterations", "remove it: 2.2.2 has no SDF collisions"),
    ("sdf_initpoints", "remove it: 2.2.2 has no SDF collisions"),
    (
        "ccd_iterations",
        "remove it: 2.2.2 has a fixed libccd iteration count",
    ),
    (
        "ccd_tolerance",
        "remove it: 2.2.2 has a fixed libccd tolerance",
    ),
    (
        "actuatorfrcrange",
        "remove it, or limit the motor instead (<motor ctrlrange=...>)",
    ),
    (
        "actuatorfrclimited",
        "remove it, or limit the motor instead (<motor ctrlrange=...>)",
    ),
    (
        "actuatorgravcomp",
        "remove it: 2.2.2 has no gravity compensation",
    ),
    ("gravcomp", "remove it: 2.2.2 has no gravity compensation"),
    (
        "frame",
        "write the bodies and geoms out without <frame> (2.2.2 has none)",
    ),
    (
        "replicate",
        "write the repeated bodies out (2.2.2 has no <replicate>)",
    ),
    ("flexcomp", "remove it: 2.2.2 has no flex bodies"),
    ("deformable", "remove it: 2.2.2 has no flex bodies"),
];

/// MuJoCo's load error, made plainer where it is about a version: a schema violation on an
/// attribute or element that 2.2.2 does not know names the version and, for the known newer
/// ones ([`NEWER_MJCF`]), the 2.2.2 way; `range` without `limited` names 2.2.2's default.
pub fn explain_load_error(msg: &str) -> String {
    const DOCS: &str = "https://mujoco.readthedocs.io/en/2.2.2/XMLreference.html";
    if msg.contains("but not `limited`") || msg.contains("but not `ctrllimited`") {
        let (attr, limited) = if msg.contains("ctrllimited") {
            ("ctrlrange", "ctrllimited")
        } else if msg.contains("forcelimited") {
            ("forcerange", "forcelimited")
        } else {
            ("range", "limited")
        };
        return format!(
            "{msg} [smfel links MuJoCo 2.2.2, whose compiler default is autolimits=\"false\" \
             (MuJoCo 2.3.0 and later default to \"true\", so newer models leave `{limited}` out): \
             write {limited}=\"true\" beside {attr}, e.g. in a <default>, or add \
             <compiler autolimits=\"true\"/>]"
        );
    }
    for what in ["unrecognized attribute: '", "unrecognized element"] {
        let Some(at) = msg.find(what) else { continue };
        let rest = &msg[at + what.len()..];
        let name: String = rest
            .trim_start_matches([' ', ':', '\'', '<'])
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let advice = NEWER_MJCF
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, a)| format!(" (a MuJoCo 2.3 or later feature): {a}"))
            .unwrap_or_else(|| {
                format!(
                    ", which may be from a later MuJoCo: write the model in 2.2.2's MJCF ({DOCS})"
                )
            });
        return format!("{msg} [smfel links MuJoCo 2.2.2, which does not know `{name}`{advice}]");
    }
    msg.to_string()
}

/// Sizes (`mjModel`'s counts), each as a `usize`.
macro_rules! counts {
    ($( $(#[doc = $doc:literal])* fn $name:ident = $field:ident; )*) => {
        impl Model {
            $(
                $(#[doc = $doc])*
                pub fn $name(&self) -> usize {
                    count(self.raw().$field)
                }
            )*
        }
    };
}

counts! {
    /// Number of generalized coordinates.
    fn nq = nq;
    /// Number of degrees of freedom.
    fn nv = nv;
    /// Number of actuators.
    fn nu = nu;
    /// Number of bodies, the world body 0 included.
    fn nbody = nbody;
    /// Number of joints.
    fn njnt = njnt;
    /// Number of geoms.
    fn ngeom = ngeom;
    /// Number of tendons.
    fn ntendon = ntendon;
    /// Number of equality constraints.
    fn neq = neq;
    /// Number of explicit contact pairs (`<contact><pair>`).
    fn npair = npair;
    /// Number of excluded body pairs (`<contact><exclude>`).
    fn nexclude = nexclude;
}

/// Names of elements, looked up in MuJoCo's `names` buffer through an address array.
macro_rules! names {
    ($( $(#[doc = $doc:literal])* fn $name:ident = $adr:ident * $len:ident; )*) => {
        impl Model {
            $(
                $(#[doc = $doc])*
                pub fn $name(&self, i: usize) -> &str {
                    // SAFETY: MuJoCo allocates the address array with `len` ints with the
                    // model; it lives and stays unwritten as long as `&self`.
                    let adr = unsafe { slice(self.raw().$adr, self.$len()) };
                    self.name_at(adr.get(i))
                }
            )*
        }
    };
}

names! {
    /// Name of body `b` (empty when unnamed or out of range).
    fn body_name = name_bodyadr * nbody;
    /// Name of joint `j` (empty when unnamed or out of range).
    fn joint_name = name_jntadr * njnt;
    /// Name of geom `g` (empty when unnamed or out of range).
    fn geom_name = name_geomadr * ngeom;
    /// Name of actuator `a` (empty when unnamed or out of range).
    fn actuator_name = name_actuatoradr * nu;
    /// Name of tendon `t` (empty when unnamed or out of range).
    fn tendon_name = name_tendonadr * ntendon;
    /// Name of equality constraint `e` (empty when unnamed or out of range).
    fn equality_name = name_eqadr * neq;
}

arrays! {
    impl Model {
        /// Body masses (kg), one per body.
        fn body_mass / body_mass_at -> [f64; nbody] = body_mass;
        /// Body positions relative to the parent (m).
        fn body_pos / body_pos_at -> [[f64; 3]; nbody] = body_pos;
        /// Body orientations relative to the parent (quaternion w, x, y, z).
        fn body_quat / body_quat_at -> [[f64; 4]; nbody] = body_quat;
        /// Centre of mass of each body in its own frame (m).
        fn body_ipos / body_ipos_at -> [[f64; 3]; nbody] = body_ipos;
        /// Orientation of each body's inertia frame (quaternion w, x, y, z).
        fn body_iquat / body_iquat_at -> [[f64; 4]; nbody] = body_iquat;
        /// Principal inertia of each body in its inertia frame (kg m²).
        fn body_inertia / body_inertia_at -> [[f64; 3]; nbody] = body_inertia;
        /// Parent of each body.
        fn body_parentid / body_parentid_at -> [i32; nbody] = body_parentid;
        /// The body each body is welded to (itself when it has a joint; 0: the world).
        fn body_weldid / body_weldid_at -> [i32; nbody] = body_weldid;
        /// Excluded body pairs (`<contact><exclude>`), each as (body1 + 1) << 16 | (body2 + 1).
        fn exclude_signature / exclude_signature_at -> [i32; nexclude] = exclude_signature;
        /// Body each joint belongs to.
        fn jnt_bodyid / jnt_bodyid_at -> [i32; njnt] = jnt_bodyid;
        /// Joint anchors in their body frames (m).
        fn jnt_pos / jnt_pos_at -> [[f64; 3]; njnt] = jnt_pos;
        /// Joint axes in their body frames.
        fn jnt_axis / jnt_axis_at -> [[f64; 3]; njnt] = jnt_axis;
        /// Joint stiffness (N m/rad).
        fn jnt_stiffness / jnt_stiffness_at -> [f64; njnt] = jnt_stiffness;
        /// Dof damping (N m s/rad).
        fn dof_damping / dof_damping_at -> [f64; nv] = dof_damping;
        /// Dof armature (kg m²).
        fn dof_armature / dof_armature_at -> [f64; nv] = dof_armature;
        /// Dof friction loss (N m).
        fn dof_frictionloss / dof_frictionloss_at -> [f64; nv] = dof_frictionloss;
        /// Reference configuration `qpos0` (for a hinge: its `ref`, rad).
        fn qpos0 / qpos0_at -> [f64; nq] = qpos0;
        /// Whether each joint has limits (`jnt_limited`).
        fn jnt_limited / jnt_limited_at -> [u8; njnt] = jnt_limited;
        /// Joint limits (rad for hinges), `[lower, upper]` per joint.
        fn jnt_range / jnt_range_at -> [[f64; 2]; njnt] = jnt_range;
        /// Start address of each joint in `qpos`.
        fn jnt_qposadr / jnt_qposadr_at -> [i32; njnt] = jnt_qposadr;
        /// Start address of each joint in `qvel`.
        fn jnt_dofadr / jnt_dofadr_at -> [i32; njnt] = jnt_dofadr;
        /// Body of each dof.
        fn dof_bodyid / dof_bodyid_at -> [i32; nv] = dof_bodyid;
        /// Number of joints of each body.
        fn body_jntnum / body_jntnum_at -> [i32; nbody] = body_jntnum;
        /// First joint of each body (−1: none).
        fn body_jntadr / body_jntadr_at -> [i32; nbody] = body_jntadr;
        /// Contact type bits of each geom.
        fn geom_contype / geom_contype_at -> [i32; ngeom] = geom_contype;
        /// Contact affinity bits of each geom.
        fn geom_conaffinity / geom_conaffinity_at -> [i32; ngeom] = geom_conaffinity;
        /// Body of each geom.
        fn geom_bodyid / geom_bodyid_at -> [i32; ngeom] = geom_bodyid;
        /// Radius of each geom's bounding sphere (m).
        fn geom_rbound / geom_rbound_at -> [f64; ngeom] = geom_rbound;
        /// Transmission type of each actuator (`mjtTrn`; see [`Model::TRN_JOINT`]).
        fn actuator_trntype / actuator_trntype_at -> [i32; nu] = actuator_trntype;
        /// Transmission target ids of each actuator, `[id, id2]` (for a joint: its joint id).
        fn actuator_trnid / actuator_trnid_at -> [[i32; 2]; nu] = actuator_trnid;
        /// Activation dynamics type of each actuator (`mjtDyn`; see [`Model::DYN_NONE`]).
        fn actuator_dyntype / actuator_dyntype_at -> [i32; nu] = actuator_dyntype;
        /// Gain type of each actuator (`mjtGain`; see [`Model::GAIN_FIXED`]).
        fn actuator_gaintype / actuator_gaintype_at -> [i32; nu] = actuator_gaintype;
        /// Gain parameters of each actuator (`mjNGAIN` = 10 per actuator).
        fn actuator_gainprm / actuator_gainprm_at -> [[f64; ffi::mjNGAIN as usize]; nu] = actuator_gainprm;
        /// Bias type of each actuator (`mjtBias`; see [`Model::BIAS_NONE`]).
        fn actuator_biastype / actuator_biastype_at -> [i32; nu] = actuator_biastype;
        /// Gear of each actuator (6 per actuator; a joint transmission uses the first).
        fn actuator_gear / actuator_gear_at -> [[f64; 6]; nu] = actuator_gear;
        /// Whether each actuator's control is limited (`ctrllimited`).
        fn actuator_ctrllimited / actuator_ctrllimited_at -> [u8; nu] = actuator_ctrllimited;
        /// Control range of each actuator, `[lower, upper]`.
        fn actuator_ctrlrange / actuator_ctrlrange_at -> [[f64; 2]; nu] = actuator_ctrlrange;
        /// Whether each actuator's force is limited (`forcelimited`).
        fn actuator_forcelimited / actuator_forcelimited_at -> [u8; nu] = actuator_forcelimited;
    }
}

arrays_mut! {
    impl Model {
        /// Body masses (kg), writable: a payload. MuJoCo reads them at every step (`mj_comPos`
        /// builds the composite inertias from them); the constants `mj_setConst` derived from them
        /// when the model was compiled (subtree masses, `dof_invweight0` of the constraint
        /// regularisation) are not recomputed.
        fn body_mass_mut -> [f64; nbody] = body_mass;
        /// Principal inertias about the centre of mass in the `body_iquat` frame (kg m²),
        /// writable; read at every step like [`Model::body_mass_mut`].
        fn body_inertia_mut -> [[f64; 3]; nbody] = body_inertia;
        /// Dof damping (N m s/rad), writable; read at every step by `mj_passive`.
        fn dof_damping_mut -> [f64; nv] = dof_damping;
        /// Dof friction loss (N m), writable; a dof with friction loss > 0 gets a friction
        /// constraint at every step (`mj_makeConstraint` counts them anew each step).
        fn dof_frictionloss_mut -> [f64; nv] = dof_frictionloss;
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from mj_loadXML, is owned by `self` and freed only here. Every Data
        // holds an Arc<Model>, so no data outlives it.
        unsafe { ffi::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mujoco::IndexError;

    #[test]
    fn per_index_accessors_name_the_array_and_its_length() {
        let m = Model::from_xml(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml"))
            .expect("the paper arm loads");
        let n = m.nbody();
        assert_eq!(m.body_mass_at(n - 1), Ok(m.body_mass()[n - 1]));
        assert_eq!(m.jnt_axis_at(0), Ok(m.jnt_axis()[0]));
        let e = m.body_mass_at(n).unwrap_err();
        assert_eq!(
            e,
            IndexError {
                array: "body_mass",
                index: n,
                len: n
            }
        );
        assert_eq!(
            e.to_string(),
            format!("index {n} is out of range for `body_mass`, which has {n} elements")
        );
    }
}
