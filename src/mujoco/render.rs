//! MuJoCo's own renderer, headless (feature `render`): an off-screen OpenGL context owned by
//! this process (Mesa's OSMesa by default, or a surfaceless EGL context: [`GlBackend`]), the
//! abstract scene (`mjvScene`) and the render context (`mjrContext`), each made once and
//! freed exactly once in `Drop`.
//!
//! Debian's `libmujoco.so.2.2.2` carries the `mjv_*` and `mjr_*` functions but links no OpenGL:
//! the caller makes a context current. A [`Renderer`] makes its own current before every call
//! that draws, so two renderers on one thread do not mix. A GL context belongs to the thread
//! that made it: a `Renderer` is neither `Send` nor `Sync` (its raw pointers make it so).
//!
//! Before MuJoCo touches the context (its own failures end the process), the renderer checks
//! what MuJoCo needs and returns a typed error naming the fix: OpenGL 1.5 or newer with
//! framebuffer objects ([`RenderError::GlTooOld`]), and an off-screen buffer as large as the
//! frame ([`RenderError::BufferTooSmall`], from `GL_MAX_RENDERBUFFER_SIZE` and
//! `GL_MAX_VIEWPORT_DIMS`).

use std::ffi::{c_int, c_void, CStr, CString};
use std::mem::MaybeUninit;
use std::ptr::NonNull;
use std::sync::OnceLock;

use super::egl::Egl;
use super::ffi::osmesa;
use super::{ffi, Data, MjError, Model};

/// The largest frame side asked of OpenGL (pixels); the context's own limit, usually 16384
/// with Mesa, is checked once it exists ([`RenderError::BufferTooSmall`]).
pub const MAX_SIDE: usize = 32768;

/// Which off-screen OpenGL context draws the frames. MuJoCo loads its OpenGL functions once
/// per process, from the first context, so a process uses one backend only
/// ([`RenderError::OtherBackend`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GlBackend {
    /// Mesa's off-screen renderer (`libosmesa6`), linked: the default.
    #[default]
    OsMesa,
    /// A surfaceless EGL context (`libegl1` with Mesa's `libegl-mesa0`), opened at run time.
    Egl,
}

impl GlBackend {
    /// The name `--gl` takes: `osmesa` or `egl`.
    pub fn name(self) -> &'static str {
        match self {
            GlBackend::OsMesa => "osmesa",
            GlBackend::Egl => "egl",
        }
    }
}

impl std::fmt::Display for GlBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for GlBackend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "osmesa" => Ok(GlBackend::OsMesa),
            "egl" => Ok(GlBackend::Egl),
            other => Err(format!("unknown OpenGL backend `{other}`: osmesa or egl")),
        }
    }
}

/// What can stop a frame.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Mesa could not create an off-screen context.
    #[error(
        "no OpenGL context: OSMesaCreateContextExt failed (Mesa's off-screen renderer, \
         Debian's libosmesa6)"
    )]
    NoContext,
    /// No surfaceless EGL context: the library is missing or a step failed.
    #[error(
        "no EGL context: {0}; install Debian's libegl1 and libegl-mesa0 (scripts/setup.sh), \
         or draw with --gl osmesa"
    )]
    NoEglContext(String),
    /// The process already draws with the other backend.
    #[error(
        "this process already draws with {first}, MuJoCo loads OpenGL once per process; \
         use --gl {first} or another process for {asked}"
    )]
    OtherBackend {
        /// The backend of the process's first renderer.
        first: GlBackend,
        /// The one asked for now.
        asked: GlBackend,
    },
    /// The context is older than what MuJoCo's renderer needs.
    #[error(
        "OpenGL {version} ({renderer}) is too old: MuJoCo needs 1.5 or newer with \
         GL_ARB_framebuffer_object; use Mesa 10 or newer, or the other --gl backend"
    )]
    GlTooOld {
        /// `GL_VERSION` as the context reports it.
        version: String,
        /// `GL_RENDERER`.
        renderer: String,
    },
    /// The context could not be made current (on its window buffer of this size; the frames
    /// are drawn into MuJoCo's own off-screen buffer).
    #[error("cannot make the off-screen OpenGL context current (window buffer {width}×{height})")]
    MakeCurrent {
        /// Asked width (pixels).
        width: usize,
        /// Asked height (pixels).
        height: usize,
    },
    /// A frame size of 0 or above [`MAX_SIDE`].
    #[error("frame size {width}×{height}: each side must be 1 to {MAX_SIDE} pixels")]
    Size {
        /// Asked width (pixels).
        width: usize,
        /// Asked height (pixels).
        height: usize,
    },
    /// The off-screen buffer can be (or came out) smaller than asked.
    #[error(
        "the off-screen buffer can be at most {got_width}×{got_height} here, smaller than the \
         {width}×{height} asked: ask for a smaller --width/--height"
    )]
    BufferTooSmall {
        /// Asked width (pixels).
        width: usize,
        /// Asked height (pixels).
        height: usize,
        /// The most the context allows, or what MuJoCo made (pixels).
        got_width: usize,
        /// The most the context allows, or what MuJoCo made (pixels).
        got_height: usize,
    },
    /// The model has no camera of that name.
    #[error("the model has no camera named {0:?}")]
    NoCamera(String),
    /// The data belongs to a model with other sizes.
    #[error("the data's model has {data} dofs, the renderer's {renderer}")]
    OtherModel {
        /// The data's model's nv.
        data: usize,
        /// The renderer's model's nv.
        renderer: usize,
    },
    /// MuJoCo itself.
    #[error(transparent)]
    Mj(#[from] MjError),
}

/// Side of OSMesa's own colour buffer (pixels): MuJoCo draws into its off-screen frame buffer
/// object, so the window buffer is only there to make the context current.
const OSMESA_SIDE: usize = 16;

/// An owned OSMesa context and the small colour buffer it is current on.
struct OsMesa {
    ctx: NonNull<osmesa::osmesa_context>,
    buffer: Vec<u8>,
}

impl OsMesa {
    fn new() -> Result<Self, RenderError> {
        // SAFETY: plain constructor; a null sharelist is allowed; returns null on failure.
        let raw = unsafe {
            osmesa::OSMesaCreateContextExt(osmesa::OSMESA_RGBA as _, 24, 8, 8, std::ptr::null_mut())
        };
        let ctx = NonNull::new(raw).ok_or(RenderError::NoContext)?;
        let gl = OsMesa {
            ctx,
            buffer: vec![0; OSMESA_SIDE * OSMESA_SIDE * 4],
        };
        if !gl.make_current() {
            return Err(RenderError::MakeCurrent {
                width: OSMESA_SIDE,
                height: OSMESA_SIDE,
            });
        }
        Ok(gl)
    }

    fn make_current(&self) -> bool {
        // SAFETY: `ctx` is a live context owned by `self`; `buffer` holds OSMESA_SIDE² RGBA
        // bytes and lives as long as the context (both are freed only in `Drop`). OSMesa writes
        // into it only during GL calls on this thread, while `self` is borrowed.
        unsafe {
            osmesa::OSMesaMakeCurrent(
                self.ctx.as_ptr(),
                self.buffer.as_ptr() as *mut c_void,
                osmesa::GL_UNSIGNED_BYTE as _,
                OSMESA_SIDE as c_int,
                OSMESA_SIDE as c_int,
            ) != 0
        }
    }

    fn proc_address(&self, name: &CStr) -> *mut c_void {
        // SAFETY: a NUL-terminated name; no other precondition.
        let f = unsafe { osmesa::OSMesaGetProcAddress(name.as_ptr()) };
        f.map_or(std::ptr::null_mut(), |f| f as *mut c_void)
    }
}

impl Drop for OsMesa {
    fn drop(&mut self) {
        // SAFETY: `ctx` came from OSMesaCreateContextExt and is destroyed only here.
        unsafe { osmesa::OSMesaDestroyContext(self.ctx.as_ptr()) }
    }
}

/// The renderer's OpenGL context, of either backend.
enum GlContext {
    OsMesa(OsMesa),
    Egl(Egl),
}

const GL_VENDOR: u32 = 0x1F00;
const GL_RENDERER: u32 = 0x1F01;
const GL_VERSION: u32 = 0x1F02;
const GL_EXTENSIONS: u32 = 0x1F03;
const GL_MAX_VIEWPORT_DIMS: u32 = 0x0D3A;
const GL_MAX_RENDERBUFFER_SIZE: u32 = 0x84E8;

/// What the current context offers MuJoCo.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GlInfo {
    /// The backend.
    pub backend: GlBackend,
    /// `GL_VENDOR`.
    pub vendor: String,
    /// `GL_RENDERER`.
    pub renderer: String,
    /// `GL_VERSION`.
    pub version: String,
    /// The largest off-screen buffer: the smaller of `GL_MAX_RENDERBUFFER_SIZE` and
    /// `GL_MAX_VIEWPORT_DIMS`, per side (pixels).
    pub max_buffer: (usize, usize),
    /// OpenGL 1.5 or newer with framebuffer objects (3.0, or `GL_ARB_framebuffer_object`).
    pub enough_for_mujoco: bool,
}

/// `major.minor` at the start of a `GL_VERSION` string (after an `OpenGL ES ` prefix).
fn gl_version(version: &str) -> Option<(u32, u32)> {
    let v = version
        .trim_start_matches("OpenGL ES ")
        .split([' ', '-'])
        .next()?;
    let mut parts = v.split('.');
    Some((parts.next()?.parse().ok()?, parts.next()?.parse().ok()?))
}

impl GlContext {
    fn new(backend: GlBackend) -> Result<Self, RenderError> {
        match backend {
            GlBackend::OsMesa => OsMesa::new().map(GlContext::OsMesa),
            GlBackend::Egl => Egl::new()
                .map(GlContext::Egl)
                .map_err(RenderError::NoEglContext),
        }
    }

    fn make_current(&self) -> Result<(), RenderError> {
        let ok = match self {
            GlContext::OsMesa(c) => c.make_current(),
            GlContext::Egl(c) => c.make_current(),
        };
        if ok {
            Ok(())
        } else {
            Err(RenderError::MakeCurrent {
                width: OSMESA_SIDE,
                height: OSMESA_SIDE,
            })
        }
    }

    fn proc_address(&self, name: &CStr) -> *mut c_void {
        match self {
            GlContext::OsMesa(c) => c.proc_address(name),
            GlContext::Egl(c) => c.proc_address(name),
        }
    }

    /// Reads what the context offers; it must be current on this thread.
    fn info(&self) -> Result<GlInfo, RenderError> {
        let backend = match self {
            GlContext::OsMesa(_) => GlBackend::OsMesa,
            GlContext::Egl(_) => GlBackend::Egl,
        };
        let get_string = self.proc_address(c"glGetString");
        let get_integerv = self.proc_address(c"glGetIntegerv");
        if get_string.is_null() || get_integerv.is_null() {
            return Err(RenderError::GlTooOld {
                version: "without glGetString".into(),
                renderer: backend.to_string(),
            });
        }
        // SAFETY: the addresses are the context's glGetString and glGetIntegerv, whose C
        // signatures (gl.h) are the ones they are cast to.
        let (get_string, get_integerv) = unsafe {
            (
                std::mem::transmute::<*mut c_void, unsafe extern "C" fn(u32) -> *const u8>(
                    get_string,
                ),
                std::mem::transmute::<*mut c_void, unsafe extern "C" fn(u32, *mut i32)>(
                    get_integerv,
                ),
            )
        };
        let text = |name: u32| {
            // SAFETY: the context is current on this thread (the caller's duty); glGetString
            // returns null or a static NUL-terminated string, copied at once.
            let p = unsafe { get_string(name) };
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: non-null and NUL-terminated (above).
                unsafe { CStr::from_ptr(p.cast()) }
                    .to_string_lossy()
                    .into_owned()
            }
        };
        let mut renderbuffer = 0;
        let mut viewport = [0; 2];
        // SAFETY: current context; GL_MAX_RENDERBUFFER_SIZE writes one int, GL_MAX_VIEWPORT_DIMS
        // two. An unknown enum (no framebuffer objects) leaves the zeros and sets a GL error.
        unsafe {
            get_integerv(GL_MAX_RENDERBUFFER_SIZE, &mut renderbuffer);
            get_integerv(GL_MAX_VIEWPORT_DIMS, viewport.as_mut_ptr());
        }
        let version = text(GL_VERSION);
        let extensions = text(GL_EXTENSIONS);
        let fbo = extensions
            .split(' ')
            .any(|e| e == "GL_ARB_framebuffer_object");
        let enough = match gl_version(&version) {
            Some(v) => v >= (3, 0) || (v >= (1, 5) && fbo),
            None => false,
        };
        let side = |v: i32| usize::try_from(v.min(renderbuffer)).unwrap_or(0);
        Ok(GlInfo {
            backend,
            vendor: text(GL_VENDOR),
            renderer: text(GL_RENDERER),
            version,
            max_buffer: (side(viewport[0]), side(viewport[1])),
            enough_for_mujoco: enough,
        })
    }
}

/// The backend of the process's first renderer.
static BACKEND: OnceLock<GlBackend> = OnceLock::new();

/// The OpenGL camera of the last frame: where it was and its frustum (MuJoCo's
/// `mjvGLCamera`, averaged over the two eyes of a mono view).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlCamera {
    /// Position (m).
    pub pos: [f64; 3],
    /// Unit forward direction.
    pub forward: [f64; 3],
    /// Unit up direction.
    pub up: [f64; 3],
    /// The frustum at the near plane: horizontal centre, bottom, top and the near distance (m).
    pub frustum: [f64; 4],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl GlCamera {
    /// Where the world point `p` lands in a `width` × `height` frame: (column, row) in
    /// pixels from the top left, or `None` behind the camera.
    pub fn project(&self, p: [f64; 3], width: usize, height: usize) -> Option<(f64, f64)> {
        let d = [p[0] - self.pos[0], p[1] - self.pos[1], p[2] - self.pos[2]];
        let f = self.forward;
        let u = self.up;
        let right = [
            f[1] * u[2] - f[2] * u[1],
            f[2] * u[0] - f[0] * u[2],
            f[0] * u[1] - f[1] * u[0],
        ];
        let z = dot(d, f);
        if z <= 0.0 {
            return None;
        }
        let [center, bottom, top, near] = self.frustum;
        let half_width = 0.5 * (top - bottom) * width as f64 / height as f64;
        let x = dot(d, right) * near / z;
        let y = dot(d, u) * near / z;
        let col = (x - (center - half_width)) / (2.0 * half_width) * width as f64;
        let row = (top - y) / (top - bottom) * height as f64;
        Some((col, row))
    }
}

/// Where the free camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeCamera {
    /// The point it looks at (m).
    pub lookat: [f64; 3],
    /// Its distance from it (m).
    pub distance: f64,
    /// Azimuth (degrees; 90 looks along +y, so the x-z plane faces the viewer).
    pub azimuth_deg: f64,
    /// Elevation (degrees; negative looks down).
    pub elevation_deg: f64,
}

/// MuJoCo's renderer on an off-screen buffer of a fixed size, for one model.
pub struct Renderer {
    model: Model,
    scene: Box<ffi::mjvScene>,
    con: Box<ffi::mjrContext>,
    opt: Box<ffi::mjvOption>,
    cam: Box<ffi::mjvCamera>,
    pert: Box<ffi::mjvPerturb>,
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    gl: GlContext,
    info: GlInfo,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("model", &self.model.path())
            .field("width", &self.width)
            .field("height", &self.height)
            .finish()
    }
}

/// A zeroed `T`, for MuJoCo's plain C structs that its `*_default*` functions then fill.
fn zeroed_box<T>() -> Box<T> {
    // SAFETY: only used for MuJoCo's C structs of numbers, arrays and pointers, for which all
    // bits zero is a valid value (null pointers, zero sizes); each is then initialised by its
    // MuJoCo default function before use.
    unsafe { Box::new(MaybeUninit::<T>::zeroed().assume_init()) }
}

impl Renderer {
    /// A renderer of `model` drawing `width` × `height` frames, with room for `max_geoms`
    /// geoms a frame (the arm and, drawn twice, its ghost), on an OSMesa context. The model is
    /// copied, so the caller's stays untouched; its off-screen buffer is resized to the frame.
    pub fn new(
        model: &Model,
        width: usize,
        height: usize,
        max_geoms: usize,
    ) -> Result<Self, RenderError> {
        Self::with_backend(model, width, height, max_geoms, GlBackend::OsMesa)
    }

    /// As [`Renderer::new`], on a context of `backend`. The first renderer of a process fixes
    /// its backend: another backend later is [`RenderError::OtherBackend`].
    pub fn with_backend(
        model: &Model,
        width: usize,
        height: usize,
        max_geoms: usize,
        backend: GlBackend,
    ) -> Result<Self, RenderError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(RenderError::Size { width, height });
        }
        let first = *BACKEND.get_or_init(|| backend);
        if first != backend {
            return Err(RenderError::OtherBackend {
                first,
                asked: backend,
            });
        }
        let gl = GlContext::new(backend)?;
        let info = gl.info()?;
        if !info.enough_for_mujoco {
            return Err(RenderError::GlTooOld {
                version: info.version,
                renderer: info.renderer,
            });
        }
        let (max_w, max_h) = info.max_buffer;
        if width > max_w || height > max_h {
            return Err(RenderError::BufferTooSmall {
                width,
                height,
                got_width: max_w,
                got_height: max_h,
            });
        }
        let mut model = model.duplicate()?;
        {
            let vis = &mut model.raw_mut().vis.global;
            vis.offwidth = vis.offwidth.max(width as c_int);
            vis.offheight = vis.offheight.max(height as c_int);
        }
        let mut scene = zeroed_box::<ffi::mjvScene>();
        let mut con = zeroed_box::<ffi::mjrContext>();
        let mut opt = zeroed_box::<ffi::mjvOption>();
        let mut cam = zeroed_box::<ffi::mjvCamera>();
        let mut pert = zeroed_box::<ffi::mjvPerturb>();
        let max_geoms = c_int::try_from(max_geoms.max(1)).unwrap_or(c_int::MAX);
        // SAFETY: every pointer is to an owned, boxed struct; the model is valid; the GL
        // context is current on this thread (GlContext::new); it offers OpenGL 1.5 with
        // framebuffer objects and buffers of the asked size (checked above). mjv_makeScene and
        // mjr_makeContext allocate what `Drop` frees with mjv_freeScene and mjr_freeContext.
        unsafe {
            ffi::mjv_defaultScene(&mut *scene);
            ffi::mjr_defaultContext(&mut *con);
            ffi::mjv_defaultOption(&mut *opt);
            ffi::mjv_defaultCamera(&mut *cam);
            ffi::mjv_defaultPerturb(&mut *pert);
            ffi::mjv_makeScene(model.ptr.as_ptr(), &mut *scene, max_geoms);
            ffi::mjr_makeContext(model.ptr.as_ptr(), &mut *con, ffi::mjFONTSCALE_150 as c_int);
            ffi::mjr_setBuffer(ffi::mjFB_OFFSCREEN as c_int, &mut *con);
            ffi::mjv_defaultFreeCamera(model.ptr.as_ptr(), &mut *cam);
        }
        let renderer = Renderer {
            model,
            scene,
            con,
            opt,
            cam,
            pert,
            width,
            height,
            rgb: vec![0; width * height * 3],
            gl,
            info,
        };
        let (got_width, got_height) = (
            super::count(renderer.con.offWidth),
            super::count(renderer.con.offHeight),
        );
        if got_width < width || got_height < height {
            return Err(RenderError::BufferTooSmall {
                width,
                height,
                got_width,
                got_height,
            });
        }
        Ok(renderer)
    }

    /// What the renderer's OpenGL context offers (backend, version, largest buffer).
    pub fn gl_info(&self) -> &GlInfo {
        &self.info
    }

    /// The frame size (pixels).
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Looks through the free camera `camera`.
    pub fn set_free_camera(&mut self, camera: FreeCamera) {
        let cam = &mut *self.cam;
        cam.type_ = ffi::mjCAMERA_FREE as c_int;
        cam.lookat = camera.lookat;
        cam.distance = camera.distance;
        cam.azimuth = camera.azimuth_deg;
        cam.elevation = camera.elevation_deg;
    }

    /// Looks through the model's camera `name`.
    pub fn set_model_camera(&mut self, name: &str) -> Result<(), RenderError> {
        let c_name = CString::new(name).map_err(|_| RenderError::NoCamera(name.into()))?;
        // SAFETY: the model is valid and `c_name` NUL-terminated for the call.
        let id = unsafe {
            ffi::mj_name2id(
                self.model.ptr.as_ptr(),
                ffi::mjOBJ_CAMERA as c_int,
                c_name.as_ptr(),
            )
        };
        if id < 0 {
            return Err(RenderError::NoCamera(name.into()));
        }
        self.cam.type_ = ffi::mjCAMERA_FIXED as c_int;
        self.cam.fixedcamid = id;
        Ok(())
    }

    /// The model's extent (m): MuJoCo's `stat.extent`, the size of the model at qpos0.
    pub fn extent(&self) -> f64 {
        self.model.raw().stat.extent
    }

    /// Draws `data` (its kinematics as the last `mj_forward` left them) and, when given,
    /// `ghost`'s dynamic geoms over it at opacity `ghost_alpha` (0 to 1), with `overlay` text
    /// (left column, right column) in the top left corner. Returns the frame: RGB rows, top
    /// row first.
    pub fn render(
        &mut self,
        data: &mut Data,
        ghost: Option<&mut Data>,
        ghost_alpha: f32,
        overlay: Option<(&str, &str)>,
    ) -> Result<&[u8], RenderError> {
        let nv = self.model.nv();
        for d in std::iter::once(&*data).chain(ghost.as_deref()) {
            if d.model().nv() != nv {
                return Err(RenderError::OtherModel {
                    data: d.model().nv(),
                    renderer: nv,
                });
            }
        }
        self.gl.make_current()?;
        let rect = ffi::mjrRect {
            left: 0,
            bottom: 0,
            width: self.width as c_int,
            height: self.height as c_int,
        };
        let texts = overlay.map(|(left, right)| {
            (
                CString::new(left.replace('\0', " ")).unwrap_or_default(),
                CString::new(right.replace('\0', " ")).unwrap_or_default(),
            )
        });
        let m = self.model.ptr.as_ptr();
        // SAFETY: the model, both datas, the scene, options, camera, perturbation and render
        // context are valid and owned (the datas borrowed mutably for the call); the datas'
        // models have this model's sizes (checked above: the renderer's model is a copy of
        // theirs); the GL context is current on this thread; `rgb` holds width × height × 3
        // bytes, what mjr_readPixels writes for `rect`.
        unsafe {
            ffi::mjv_updateScene(
                m,
                data.as_mut_ptr(),
                &*self.opt,
                &*self.pert,
                &mut *self.cam,
                ffi::mjCAT_ALL as c_int,
                &mut *self.scene,
            );
            if let Some(ghost) = ghost {
                let first = super::count(self.scene.ngeom);
                ffi::mjv_addGeoms(
                    m,
                    ghost.as_mut_ptr(),
                    &*self.opt,
                    &*self.pert,
                    ffi::mjCAT_DYNAMIC as c_int,
                    &mut *self.scene,
                );
                let last = super::count(self.scene.ngeom);
                let geoms = super::slice_mut(self.scene.geoms, last);
                for g in &mut geoms[first..] {
                    g.rgba = [0.85, 0.85, 0.9, ghost_alpha.clamp(0.0, 1.0)];
                }
            }
            ffi::mjr_render(rect, &mut *self.scene, &*self.con);
            if let Some((left, right)) = &texts {
                ffi::mjr_overlay(
                    ffi::mjFONT_NORMAL as c_int,
                    ffi::mjGRID_TOPLEFT as c_int,
                    rect,
                    left.as_ptr(),
                    right.as_ptr(),
                    &*self.con,
                );
            }
            ffi::mjr_readPixels(
                self.rgb.as_mut_ptr(),
                std::ptr::null_mut(),
                rect,
                &*self.con,
            );
        }
        // MuJoCo reads the buffer bottom row first; frames go out top row first.
        let row = self.width * 3;
        for y in 0..self.height / 2 {
            let (top, bottom) = self.rgb.split_at_mut((self.height - 1 - y) * row);
            top[y * row..(y + 1) * row].swap_with_slice(&mut bottom[..row]);
        }
        Ok(&self.rgb)
    }

    /// The OpenGL camera of the last frame (both eyes averaged).
    pub fn gl_camera(&self) -> GlCamera {
        let [a, b] = self.scene.camera;
        let avg = |x: [f32; 3], y: [f32; 3]| {
            [
                0.5 * (f64::from(x[0]) + f64::from(y[0])),
                0.5 * (f64::from(x[1]) + f64::from(y[1])),
                0.5 * (f64::from(x[2]) + f64::from(y[2])),
            ]
        };
        GlCamera {
            pos: avg(a.pos, b.pos),
            forward: avg(a.forward, b.forward),
            up: avg(a.up, b.up),
            frustum: [
                f64::from(a.frustum_center),
                f64::from(a.frustum_bottom),
                f64::from(a.frustum_top),
                f64::from(a.frustum_near),
            ],
        }
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // The context must be current to free its GL objects; if it cannot be made current,
        // freeing them would touch another context, so they go with the context instead.
        let current = self.gl.make_current().is_ok();
        // SAFETY: the scene and the render context were made in `new` and are freed only
        // here, before the GL context (a later field) is destroyed.
        unsafe {
            if current {
                ffi::mjr_freeContext(&mut *self.con);
            }
            ffi::mjv_freeScene(&mut *self.scene);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gl_versions_are_read_from_the_start_of_the_string() {
        assert_eq!(
            gl_version("4.5 (Compatibility Profile) Mesa 22.3.6"),
            Some((4, 5))
        );
        assert_eq!(gl_version("1.4 Mesa 22.3.6"), Some((1, 4)));
        assert_eq!(gl_version("OpenGL ES 3.2 Mesa"), Some((3, 2)));
        assert_eq!(gl_version("2.1.2-vendor"), Some((2, 1)));
        assert_eq!(gl_version(""), None);
        assert_eq!("egl".parse::<GlBackend>(), Ok(GlBackend::Egl));
        assert!("vulkan".parse::<GlBackend>().is_err());
    }
}
