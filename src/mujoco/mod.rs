//! The only place in smfel with `unsafe`: a thin, owning wrapper over MuJoCo 2.2's C API.
//!
//! * [`Model`] owns an `mjModel*` loaded from MJCF and frees it exactly once in `Drop`.
//! * [`Data`] owns an `mjData*` and holds an `Arc<Model>`, so the model outlives its data by
//!   construction.
//! * Every step reads MuJoCo's warning counters: the engine silently resets a diverged state
//!   (`mjWARN_BADQACC` and friends), and [`Data::step`] turns that into an [`MjError::Warning`].
//! * MuJoCo's user warning/error hooks are installed once (behind a `Once`) so that warnings
//!   never reach stdout or `MUJOCO_LOG.TXT` behind the program's back, and no Rust panic can
//!   unwind through C frames.

mod ffi;

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;
use std::sync::{Arc, Once};

pub use ffi::mjtNum;

/// Size of the error buffer handed to `mj_loadXML` (MuJoCo's own sample uses 1000).
const ERROR_BUF_LEN: usize = 1000;

/// Errors raised by the MuJoCo layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The MJCF file could not be read or compiled.
    #[error("{}: {reason}", path.display())]
    Load {
        /// The model file.
        path: PathBuf,
        /// What went wrong, in MuJoCo's or the OS's words.
        reason: String,
    },
    /// The shared library is not the version the bindings were generated from.
    #[error(
        "libmujoco reports version {library}, but smfel was built against the 2.2 header \
         version {header}; install libmujoco2.2.2 or rebuild against the installed headers"
    )]
    Version {
        /// `mj_version()` of the loaded library.
        library: i32,
        /// `mjVERSION_HEADER` of the headers.
        header: i32,
    },
    /// `mj_makeData` returned null.
    #[error("mj_makeData failed to allocate the simulation data")]
    MakeData,
    /// MuJoCo raised a warning during a step (it may have reset the state).
    #[error("MuJoCo warning {kind} (info {info}) at simulated time {time_s} s{}", message_suffix(.message))]
    Warning {
        /// Which warning (`mjWARN_*`).
        kind: Warning,
        /// MuJoCo's `lastinfo` (for bad numbers: the index of the offending dof).
        info: i32,
        /// Simulated time before the step that raised it.
        time_s: f64,
        /// MuJoCo's own message, if its warning hook delivered one.
        message: Option<String>,
    },
}

fn message_suffix(message: &Option<String>) -> String {
    message
        .as_ref()
        .map(|m| format!(": {m}"))
        .unwrap_or_default()
}

/// MuJoCo's warning kinds (`mjtWarning`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[non_exhaustive]
pub enum Warning {
    /// (Near) singular inertia matrix.
    Inertia,
    /// Too many contacts.
    ContactFull,
    /// Too many constraints.
    ConstraintFull,
    /// Too many visual geoms.
    VGeomFull,
    /// Bad number in qpos; the engine reset the state.
    BadQpos,
    /// Bad number in qvel; the engine reset the state.
    BadQvel,
    /// Bad number in qacc; the engine reset the state.
    BadQacc,
    /// Bad number in ctrl; the engine zeroed the controls.
    BadCtrl,
}

impl Warning {
    const ALL: [Warning; 8] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Warning::Inertia => "mjWARN_INERTIA",
            Warning::ContactFull => "mjWARN_CONTACTFULL",
            Warning::ConstraintFull => "mjWARN_CNSTRFULL",
            Warning::VGeomFull => "mjWARN_VGEOMFULL",
            Warning::BadQpos => "mjWARN_BADQPOS",
            Warning::BadQvel => "mjWARN_BADQVEL",
            Warning::BadQacc => "mjWARN_BADQACC",
            Warning::BadCtrl => "mjWARN_BADCTRL",
        };
        f.write_str(name)
    }
}

const N_WARNINGS: usize = ffi::mjNWARNING as usize;
const _: () = assert!(N_WARNINGS >= Warning::ALL.len());

/// Exit code when MuJoCo raises a fatal error (`mju_error`). MuJoCo cannot continue after one,
/// so the process ends at once; files still open are not flushed.
pub const FATAL_EXIT_CODE: i32 = 5;

static INIT: Once = Once::new();

thread_local! {
    /// The last message MuJoCo passed to its warning hook on this thread. MuJoCo calls the
    /// hook on the thread that runs the step, so parallel runs never see each other's text.
    static LAST_WARNING: RefCell<Option<String>> = const { RefCell::new(None) };
}

extern "C" fn on_warning(msg: *const c_char) {
    // Never panic here: this runs inside MuJoCo's C frames.
    if msg.is_null() {
        return;
    }
    // SAFETY: MuJoCo passes a NUL-terminated message that lives for the duration of the call.
    let text = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    let _ = LAST_WARNING.try_with(|slot| {
        if let Ok(mut slot) = slot.try_borrow_mut() {
            *slot = Some(text);
        }
    });
}

extern "C" fn on_error(msg: *const c_char) {
    // MuJoCo's errors are fatal (its default handler calls exit after waiting for Enter).
    // Say so on one line and exit without unwinding through C.
    let text = if msg.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: as in `on_warning`.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    };
    eprintln!("error: MuJoCo fatal error: {text}");
    std::process::exit(FATAL_EXIT_CODE);
}

fn take_last_warning() -> Option<String> {
    LAST_WARNING
        .try_with(|slot| slot.try_borrow_mut().ok().and_then(|mut slot| slot.take()))
        .ok()
        .flatten()
}

/// Checks the library version once and installs the warning/error hooks.
fn init() -> Result<(), MjError> {
    INIT.call_once(|| {
        // SAFETY: the hooks are plain global function pointers that MuJoCo reads before
        // calling; they are written once, before any model exists, behind `Once`.
        unsafe {
            ffi::mju_user_warning = Some(on_warning);
            ffi::mju_user_error = Some(on_error);
        }
    });
    let library = version();
    let header = ffi::mjVERSION_HEADER as i32;
    if library == header {
        Ok(())
    } else {
        Err(MjError::Version { library, header })
    }
}

/// `mj_version()` of the linked library (222 for 2.2.2).
pub fn version() -> i32 {
    // SAFETY: `mj_version` takes no arguments and only returns a constant.
    unsafe { ffi::mj_version() }
}

/// Builds a slice over an array that MuJoCo owns.
///
/// # Safety
/// `ptr` must point to `len` initialised `T`s that stay valid and unaliased by writes for `'a`.
unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// As for [`slice`], and the memory must be writable and not aliased for `'a`.
unsafe fn slice_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if len == 0 || ptr.is_null() {
        &mut []
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}

fn count(n: c_int) -> usize {
    usize::try_from(n).unwrap_or(0)
}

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
        }) as c_int
    }
}

/// A compiled MuJoCo model (`mjModel`), immutable once loaded.
#[derive(Debug)]
pub struct Model {
    ptr: NonNull<ffi::mjModel>,
    path: PathBuf,
}

// SAFETY: the wrapper mutates the mjModel only through `&mut self` (the scenario mutators:
// masses, inertias, damping, friction loss), which the borrow checker makes exclusive, and
// MuJoCo only reads a model through `const mjModel*` during simulation, so it can be sent and
// shared across threads.
unsafe impl Send for Model {}
// SAFETY: see above; every `&self` accessor only reads.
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
            Err(e) => return Err(load_err(format!("cannot open model file: {e}"))),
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
                Err(load_err(msg))
            }
        }
    }

    /// The file the model was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn raw(&self) -> &ffi::mjModel {
        // SAFETY: `ptr` is a valid model owned by `self` for its whole lifetime.
        unsafe { self.ptr.as_ref() }
    }

    /// Number of generalized coordinates.
    pub fn nq(&self) -> usize {
        count(self.raw().nq)
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        count(self.raw().nv)
    }
    /// Number of actuators.
    pub fn nu(&self) -> usize {
        count(self.raw().nu)
    }
    /// Number of bodies, the world body 0 included.
    pub fn nbody(&self) -> usize {
        count(self.raw().nbody)
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        count(self.raw().njnt)
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        count(self.raw().ngeom)
    }
    /// Physics timestep `opt.timestep` (s).
    pub fn timestep_s(&self) -> f64 {
        self.raw().opt.timestep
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

    /// Body masses (kg), one per body.
    pub fn body_mass(&self) -> &[f64] {
        // SAFETY: body_mass holds nbody values owned by the model.
        unsafe { slice(self.raw().body_mass, self.nbody()) }
    }
    /// Body positions relative to the parent (m).
    pub fn body_pos(&self) -> &[[f64; 3]] {
        // SAFETY: body_pos holds nbody x 3 values; `[f64; 3]` has the same layout.
        unsafe { slice(self.raw().body_pos.cast(), self.nbody()) }
    }
    /// Body orientations relative to the parent (quaternion w, x, y, z).
    pub fn body_quat(&self) -> &[[f64; 4]] {
        // SAFETY: body_quat holds nbody x 4 values.
        unsafe { slice(self.raw().body_quat.cast(), self.nbody()) }
    }
    /// Centre of mass of each body in its own frame (m).
    pub fn body_ipos(&self) -> &[[f64; 3]] {
        // SAFETY: body_ipos holds nbody x 3 values.
        unsafe { slice(self.raw().body_ipos.cast(), self.nbody()) }
    }
    /// Orientation of each body's inertia frame (quaternion w, x, y, z).
    pub fn body_iquat(&self) -> &[[f64; 4]] {
        // SAFETY: body_iquat holds nbody x 4 values.
        unsafe { slice(self.raw().body_iquat.cast(), self.nbody()) }
    }
    /// Principal inertia of each body in its inertia frame (kg m²).
    pub fn body_inertia(&self) -> &[[f64; 3]] {
        // SAFETY: body_inertia holds nbody x 3 values.
        unsafe { slice(self.raw().body_inertia.cast(), self.nbody()) }
    }
    /// Parent of each body.
    pub fn body_parentid(&self) -> &[i32] {
        // SAFETY: body_parentid holds nbody values.
        unsafe { slice(self.raw().body_parentid, self.nbody()) }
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
    /// Body each joint belongs to.
    pub fn jnt_bodyid(&self) -> &[i32] {
        // SAFETY: jnt_bodyid holds njnt values.
        unsafe { slice(self.raw().jnt_bodyid, self.njnt()) }
    }
    /// Joint anchors in their body frames (m).
    pub fn jnt_pos(&self) -> &[[f64; 3]] {
        // SAFETY: jnt_pos holds njnt x 3 values.
        unsafe { slice(self.raw().jnt_pos.cast(), self.njnt()) }
    }
    /// Joint axes in their body frames.
    pub fn jnt_axis(&self) -> &[[f64; 3]] {
        // SAFETY: jnt_axis holds njnt x 3 values.
        unsafe { slice(self.raw().jnt_axis.cast(), self.njnt()) }
    }
    /// Joint stiffness (N m/rad).
    pub fn jnt_stiffness(&self) -> &[f64] {
        // SAFETY: jnt_stiffness holds njnt values.
        unsafe { slice(self.raw().jnt_stiffness, self.njnt()) }
    }
    /// Dof damping (N m s/rad).
    pub fn dof_damping(&self) -> &[f64] {
        // SAFETY: dof_damping holds nv values.
        unsafe { slice(self.raw().dof_damping, self.nv()) }
    }
    /// Dof armature (kg m²).
    pub fn dof_armature(&self) -> &[f64] {
        // SAFETY: dof_armature holds nv values.
        unsafe { slice(self.raw().dof_armature, self.nv()) }
    }
    /// Dof friction loss (N m).
    pub fn dof_frictionloss(&self) -> &[f64] {
        // SAFETY: dof_frictionloss holds nv values.
        unsafe { slice(self.raw().dof_frictionloss, self.nv()) }
    }
    /// Whether actuator `a` is a direct torque motor on joint `joint` with gear `gear[0]`
    /// (transmission = joint, gain = fixed 1, no bias, no activation dynamics), and its gear.
    pub fn actuator_motor(&self, a: usize) -> Option<(usize, f64, bool)> {
        let m = self.raw();
        let nu = self.nu();
        if a >= nu {
            return None;
        }
        // SAFETY: each of these arrays holds nu (x width) values owned by the model.
        let (trntype, dyntype, gaintype, biastype, trnid, gain, gear, limited) = unsafe {
            (
                slice(m.actuator_trntype, nu)[a],
                slice(m.actuator_dyntype, nu)[a],
                slice(m.actuator_gaintype, nu)[a],
                slice(m.actuator_biastype, nu)[a],
                slice(m.actuator_trnid, 2 * nu)[2 * a],
                slice(m.actuator_gainprm, ffi::mjNGAIN as usize * nu)[ffi::mjNGAIN as usize * a],
                slice(m.actuator_gear, 6 * nu)[6 * a],
                slice(m.actuator_ctrllimited, nu)[a] != 0,
            )
        };
        let motor = trntype == ffi::mjTRN_JOINT as c_int
            && dyntype == ffi::mjDYN_NONE as c_int
            && gaintype == ffi::mjGAIN_FIXED as c_int
            && biastype == ffi::mjBIAS_NONE as c_int
            && gain == 1.0;
        if motor {
            Some((count(trnid), gear, limited))
        } else {
            None
        }
    }

    // ---- Serial-chain accessors (robot.rs): sizes, names, options, joints, geoms, actuators.

    /// Number of tendons.
    pub fn ntendon(&self) -> usize {
        count(self.raw().ntendon)
    }
    /// Number of equality constraints.
    pub fn neq(&self) -> usize {
        count(self.raw().neq)
    }
    /// Number of explicit contact pairs (`<contact><pair>`).
    pub fn npair(&self) -> usize {
        count(self.raw().npair)
    }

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
    /// Name of body `b` (empty when unnamed or out of range).
    pub fn body_name(&self, b: usize) -> &str {
        // SAFETY: name_bodyadr holds nbody values.
        let adr = unsafe { slice(self.raw().name_bodyadr, self.nbody()) };
        self.name_at(adr.get(b))
    }
    /// Name of joint `j` (empty when unnamed or out of range).
    pub fn joint_name(&self, j: usize) -> &str {
        // SAFETY: name_jntadr holds njnt values.
        let adr = unsafe { slice(self.raw().name_jntadr, self.njnt()) };
        self.name_at(adr.get(j))
    }
    /// Name of geom `g` (empty when unnamed or out of range).
    pub fn geom_name(&self, g: usize) -> &str {
        // SAFETY: name_geomadr holds ngeom values.
        let adr = unsafe { slice(self.raw().name_geomadr, self.ngeom()) };
        self.name_at(adr.get(g))
    }
    /// Name of actuator `a` (empty when unnamed or out of range).
    pub fn actuator_name(&self, a: usize) -> &str {
        // SAFETY: name_actuatoradr holds nu values.
        let adr = unsafe { slice(self.raw().name_actuatoradr, self.nu()) };
        self.name_at(adr.get(a))
    }
    /// Name of tendon `t` (empty when unnamed or out of range).
    pub fn tendon_name(&self, t: usize) -> &str {
        // SAFETY: name_tendonadr holds ntendon values.
        let adr = unsafe { slice(self.raw().name_tendonadr, self.ntendon()) };
        self.name_at(adr.get(t))
    }
    /// Name of equality constraint `e` (empty when unnamed or out of range).
    pub fn equality_name(&self, e: usize) -> &str {
        // SAFETY: name_eqadr holds neq values.
        let adr = unsafe { slice(self.raw().name_eqadr, self.neq()) };
        self.name_at(adr.get(e))
    }

    /// Whether `flag` is set in `opt.disableflags`.
    pub fn disabled(&self, flag: DisableFlag) -> bool {
        self.raw().opt.disableflags & flag.bit() != 0
    }
    /// Sets (or clears) `flag` in `opt.disableflags`. `&mut self`: only while the model is not
    /// yet shared with a [`Data`] (each holds an `Arc` of its model).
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

    /// Reference configuration `qpos0` (for a hinge: its `ref`, rad).
    pub fn qpos0(&self) -> &[f64] {
        // SAFETY: qpos0 holds nq values.
        unsafe { slice(self.raw().qpos0, self.nq()) }
    }
    /// Whether each joint has limits (`jnt_limited`).
    pub fn jnt_limited(&self) -> &[u8] {
        // SAFETY: jnt_limited holds njnt mjtByte (unsigned char) values.
        unsafe { slice(self.raw().jnt_limited, self.njnt()) }
    }
    /// Joint limits (rad for hinges), `[lower, upper]` per joint.
    pub fn jnt_range(&self) -> &[[f64; 2]] {
        // SAFETY: jnt_range holds njnt x 2 values.
        unsafe { slice(self.raw().jnt_range.cast(), self.njnt()) }
    }
    /// Start address of each joint in `qpos`.
    pub fn jnt_qposadr(&self) -> &[i32] {
        // SAFETY: jnt_qposadr holds njnt values.
        unsafe { slice(self.raw().jnt_qposadr, self.njnt()) }
    }
    /// Start address of each joint in `qvel`.
    pub fn jnt_dofadr(&self) -> &[i32] {
        // SAFETY: jnt_dofadr holds njnt values.
        unsafe { slice(self.raw().jnt_dofadr, self.njnt()) }
    }
    /// Body of each dof.
    pub fn dof_bodyid(&self) -> &[i32] {
        // SAFETY: dof_bodyid holds nv values.
        unsafe { slice(self.raw().dof_bodyid, self.nv()) }
    }
    /// Number of joints of each body.
    pub fn body_jntnum(&self) -> &[i32] {
        // SAFETY: body_jntnum holds nbody values.
        unsafe { slice(self.raw().body_jntnum, self.nbody()) }
    }
    /// First joint of each body (−1: none).
    pub fn body_jntadr(&self) -> &[i32] {
        // SAFETY: body_jntadr holds nbody values.
        unsafe { slice(self.raw().body_jntadr, self.nbody()) }
    }
    /// Contact type bits of each geom.
    pub fn geom_contype(&self) -> &[i32] {
        // SAFETY: geom_contype holds ngeom values.
        unsafe { slice(self.raw().geom_contype, self.ngeom()) }
    }
    /// Contact affinity bits of each geom.
    pub fn geom_conaffinity(&self) -> &[i32] {
        // SAFETY: geom_conaffinity holds ngeom values.
        unsafe { slice(self.raw().geom_conaffinity, self.ngeom()) }
    }
    /// Body of each geom.
    pub fn geom_bodyid(&self) -> &[i32] {
        // SAFETY: geom_bodyid holds ngeom values.
        unsafe { slice(self.raw().geom_bodyid, self.ngeom()) }
    }

    /// Transmission type of each actuator (`mjtTrn`; see [`Model::TRN_JOINT`]).
    pub fn actuator_trntype(&self) -> &[i32] {
        // SAFETY: actuator_trntype holds nu values.
        unsafe { slice(self.raw().actuator_trntype, self.nu()) }
    }
    /// Transmission target ids of each actuator, `[id, id2]` (for a joint: its joint id).
    pub fn actuator_trnid(&self) -> &[[i32; 2]] {
        // SAFETY: actuator_trnid holds nu x 2 values.
        unsafe { slice(self.raw().actuator_trnid.cast(), self.nu()) }
    }
    /// Activation dynamics type of each actuator (`mjtDyn`; see [`Model::DYN_NONE`]).
    pub fn actuator_dyntype(&self) -> &[i32] {
        // SAFETY: actuator_dyntype holds nu values.
        unsafe { slice(self.raw().actuator_dyntype, self.nu()) }
    }
    /// Gain type of each actuator (`mjtGain`; see [`Model::GAIN_FIXED`]).
    pub fn actuator_gaintype(&self) -> &[i32] {
        // SAFETY: actuator_gaintype holds nu values.
        unsafe { slice(self.raw().actuator_gaintype, self.nu()) }
    }
    /// Gain parameters of each actuator (`mjNGAIN` = 10 per actuator).
    pub fn actuator_gainprm(&self) -> &[[f64; ffi::mjNGAIN as usize]] {
        // SAFETY: actuator_gainprm holds nu x mjNGAIN values.
        unsafe { slice(self.raw().actuator_gainprm.cast(), self.nu()) }
    }
    /// Bias type of each actuator (`mjtBias`; see [`Model::BIAS_NONE`]).
    pub fn actuator_biastype(&self) -> &[i32] {
        // SAFETY: actuator_biastype holds nu values.
        unsafe { slice(self.raw().actuator_biastype, self.nu()) }
    }
    /// Gear of each actuator (6 per actuator; a joint transmission uses the first).
    pub fn actuator_gear(&self) -> &[[f64; 6]] {
        // SAFETY: actuator_gear holds nu x 6 values.
        unsafe { slice(self.raw().actuator_gear.cast(), self.nu()) }
    }
    /// Whether each actuator's control is limited (`ctrllimited`).
    pub fn actuator_ctrllimited(&self) -> &[u8] {
        // SAFETY: actuator_ctrllimited holds nu mjtByte values.
        unsafe { slice(self.raw().actuator_ctrllimited, self.nu()) }
    }
    /// Control range of each actuator, `[lower, upper]`.
    pub fn actuator_ctrlrange(&self) -> &[[f64; 2]] {
        // SAFETY: actuator_ctrlrange holds nu x 2 values.
        unsafe { slice(self.raw().actuator_ctrlrange.cast(), self.nu()) }
    }
    /// Whether each actuator's force is limited (`forcelimited`).
    pub fn actuator_forcelimited(&self) -> &[u8] {
        // SAFETY: actuator_forcelimited holds nu mjtByte values.
        unsafe { slice(self.raw().actuator_forcelimited, self.nu()) }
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

    fn raw_mut(&mut self) -> &mut ffi::mjModel {
        // SAFETY: `ptr` is a valid model owned by `self`; `&mut self` makes the borrow exclusive.
        unsafe { self.ptr.as_mut() }
    }

    /// Body masses (kg), writable: a payload. MuJoCo reads them at every step (`mj_comPos`
    /// builds the composite inertias from them); the constants `mj_setConst` derived from them
    /// when the model was compiled (subtree masses, `dof_invweight0` of the constraint
    /// regularisation) are not recomputed.
    pub fn body_mass_mut(&mut self) -> &mut [f64] {
        let n = self.nbody();
        // SAFETY: body_mass holds nbody values owned by the model; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw_mut().body_mass, n) }
    }
    /// Principal inertias about the centre of mass in the `body_iquat` frame (kg m²),
    /// writable; read at every step like [`Model::body_mass_mut`].
    pub fn body_inertia_mut(&mut self) -> &mut [[f64; 3]] {
        let n = self.nbody();
        // SAFETY: body_inertia holds nbody x 3 values; `[f64; 3]` has the same layout;
        // exclusive through `&mut self`.
        unsafe { slice_mut(self.raw_mut().body_inertia.cast(), n) }
    }
    /// Dof damping (N m s/rad), writable; read at every step by `mj_passive`.
    pub fn dof_damping_mut(&mut self) -> &mut [f64] {
        let n = self.nv();
        // SAFETY: dof_damping holds nv values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw_mut().dof_damping, n) }
    }
    /// Dof friction loss (N m), writable; a dof with friction loss > 0 gets a friction
    /// constraint at every step (`mj_makeConstraint` counts them anew each step).
    pub fn dof_frictionloss_mut(&mut self) -> &mut [f64] {
        let n = self.nv();
        // SAFETY: dof_frictionloss holds nv values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw_mut().dof_frictionloss, n) }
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

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from mj_loadXML, is owned by `self` and freed only here. Every Data
        // holds an Arc<Model>, so no data outlives it.
        unsafe { ffi::mj_deleteModel(self.ptr.as_ptr()) }
    }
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

    fn raw(&self) -> &ffi::mjData {
        // SAFETY: `ptr` is valid and owned by `self`.
        unsafe { self.ptr.as_ref() }
    }

    fn m(&self) -> *const ffi::mjModel {
        self.model.ptr.as_ptr()
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.raw().time
    }
    /// Joint positions.
    pub fn qpos(&self) -> &[f64] {
        // SAFETY: qpos holds nq values owned by this data; `&self` forbids concurrent writes.
        unsafe { slice(self.raw().qpos, self.model.nq()) }
    }
    /// Joint positions, writable.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        // SAFETY: as above, and `&mut self` makes the borrow exclusive.
        unsafe { slice_mut(self.raw().qpos, self.model.nq()) }
    }
    /// Joint velocities.
    pub fn qvel(&self) -> &[f64] {
        // SAFETY: qvel holds nv values.
        unsafe { slice(self.raw().qvel, self.model.nv()) }
    }
    /// Joint velocities, writable.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        // SAFETY: qvel holds nv values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw().qvel, self.model.nv()) }
    }
    /// Joint accelerations (input of `mj_inverse`, output of `mj_forward`).
    pub fn qacc(&self) -> &[f64] {
        // SAFETY: qacc holds nv values.
        unsafe { slice(self.raw().qacc, self.model.nv()) }
    }
    /// Joint accelerations, writable (set before [`Data::inverse`]).
    pub fn qacc_mut(&mut self) -> &mut [f64] {
        // SAFETY: qacc holds nv values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw().qacc, self.model.nv()) }
    }
    /// Actuator controls.
    pub fn ctrl(&self) -> &[f64] {
        // SAFETY: ctrl holds nu values.
        unsafe { slice(self.raw().ctrl, self.model.nu()) }
    }
    /// Actuator controls, writable.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        // SAFETY: ctrl holds nu values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw().ctrl, self.model.nu()) }
    }
    /// Generalized forces applied directly to the dofs (disturbances), writable.
    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        // SAFETY: qfrc_applied holds nv values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw().qfrc_applied, self.model.nv()) }
    }
    /// Generalized forces applied directly to the dofs.
    pub fn qfrc_applied(&self) -> &[f64] {
        // SAFETY: qfrc_applied holds nv values.
        unsafe { slice(self.raw().qfrc_applied, self.model.nv()) }
    }
    /// The constraint solver's warm start, part of the state a step depends on.
    pub fn qacc_warmstart(&self) -> &[f64] {
        // SAFETY: qacc_warmstart holds nv values.
        unsafe { slice(self.raw().qacc_warmstart, self.model.nv()) }
    }
    /// The warm start, writable (to restore a snapshot).
    pub fn qacc_warmstart_mut(&mut self) -> &mut [f64] {
        // SAFETY: qacc_warmstart holds nv values; exclusive through `&mut self`.
        unsafe { slice_mut(self.raw().qacc_warmstart, self.model.nv()) }
    }
    /// Sets the simulated time (to restore a snapshot).
    pub fn set_time_s(&mut self, t_s: f64) {
        // SAFETY: `ptr` is valid and owned by `self`; `&mut self` makes the write exclusive.
        unsafe { self.ptr.as_mut().time = t_s };
    }
    /// Bias forces C(q, q̇) q̇ + G(q), valid after [`Data::forward`] or [`Data::inverse`].
    pub fn qfrc_bias(&self) -> &[f64] {
        // SAFETY: qfrc_bias holds nv values.
        unsafe { slice(self.raw().qfrc_bias, self.model.nv()) }
    }
    /// Generalized force that produces `qacc`, valid after [`Data::inverse`].
    pub fn qfrc_inverse(&self) -> &[f64] {
        // SAFETY: qfrc_inverse holds nv values.
        unsafe { slice(self.raw().qfrc_inverse, self.model.nv()) }
    }
    /// Passive forces (springs, damping, fluid), valid after [`Data::forward`] or
    /// [`Data::inverse`].
    pub fn qfrc_passive(&self) -> &[f64] {
        // SAFETY: qfrc_passive holds nv values.
        unsafe { slice(self.raw().qfrc_passive, self.model.nv()) }
    }
    /// Constraint forces in joint space (friction loss, limits, contacts), valid after
    /// [`Data::forward`].
    pub fn qfrc_constraint(&self) -> &[f64] {
        // SAFETY: qfrc_constraint holds nv values.
        unsafe { slice(self.raw().qfrc_constraint, self.model.nv()) }
    }
    /// Actuator forces in joint space, valid after [`Data::forward`].
    pub fn qfrc_actuator(&self) -> &[f64] {
        // SAFETY: qfrc_actuator holds nv values.
        unsafe { slice(self.raw().qfrc_actuator, self.model.nv()) }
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

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from mj_makeData, is owned by `self` and freed only here; the
        // model it was made for is still alive through `self.model`.
        unsafe { ffi::mj_deleteData(self.ptr.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_matches_header() {
        init().expect("the linked libmujoco must match the 2.2 headers");
        assert_eq!(version(), 222);
    }
}
