//! MuJoCo's own renderer, headless (feature `render`): an off-screen OpenGL context of Mesa
//! (OSMesa) owned by this process, the abstract scene (`mjvScene`) and the render context
//! (`mjrContext`), each made once and freed exactly once in `Drop`.
//!
//! Debian's `libmujoco.so.2.2.2` carries the `mjv_*` and `mjr_*` functions but links no OpenGL:
//! the caller makes a context current. A [`Renderer`] makes its own current before every call
//! that draws, so two renderers on one thread do not mix. A GL context belongs to the thread
//! that made it: a `Renderer` is neither `Send` nor `Sync` (its raw pointers make it so).

use std::ffi::{c_int, c_void, CString};
use std::mem::MaybeUninit;
use std::ptr::NonNull;

use super::ffi::osmesa;
use super::{ffi, Data, MjError, Model};

/// The largest frame side (pixels): Mesa's off-screen limit on this kind of machine is 16384.
pub const MAX_SIDE: usize = 8192;

/// What can stop a frame.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Mesa could not create an off-screen context.
    #[error(
        "no OpenGL context: OSMesaCreateContextExt failed (Mesa's off-screen renderer, \
         Debian's libosmesa6)"
    )]
    NoContext,
    /// The context could not be made current on a frame buffer of this size.
    #[error("cannot make the off-screen OpenGL context current at {width}×{height}")]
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
    /// MuJoCo's off-screen buffer came out smaller than asked.
    #[error("MuJoCo's off-screen buffer is {got_width}×{got_height}, smaller than the {width}×{height} asked")]
    BufferTooSmall {
        /// Asked width (pixels).
        width: usize,
        /// Asked height (pixels).
        height: usize,
        /// What MuJoCo made (pixels).
        got_width: usize,
        /// What MuJoCo made (pixels).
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

/// An owned OSMesa context and the colour buffer it draws its window into.
struct GlContext {
    ctx: NonNull<osmesa::osmesa_context>,
    buffer: Vec<u8>,
    width: usize,
    height: usize,
}

impl GlContext {
    fn new(width: usize, height: usize) -> Result<Self, RenderError> {
        // SAFETY: plain constructor; a null sharelist is allowed; returns null on failure.
        let raw = unsafe {
            osmesa::OSMesaCreateContextExt(osmesa::OSMESA_RGBA as _, 24, 8, 8, std::ptr::null_mut())
        };
        let ctx = NonNull::new(raw).ok_or(RenderError::NoContext)?;
        let gl = GlContext {
            ctx,
            buffer: vec![0; width * height * 4],
            width,
            height,
        };
        gl.make_current()?;
        Ok(gl)
    }

    fn make_current(&self) -> Result<(), RenderError> {
        // SAFETY: `ctx` is a live context owned by `self`; `buffer` holds width × height RGBA
        // bytes and lives as long as the context (both are freed only in `Drop`). OSMesa writes
        // into it only during GL calls on this thread, while `self` is borrowed.
        let ok = unsafe {
            osmesa::OSMesaMakeCurrent(
                self.ctx.as_ptr(),
                self.buffer.as_ptr() as *mut c_void,
                osmesa::GL_UNSIGNED_BYTE as _,
                self.width as c_int,
                self.height as c_int,
            )
        };
        if ok == 0 {
            return Err(RenderError::MakeCurrent {
                width: self.width,
                height: self.height,
            });
        }
        Ok(())
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // SAFETY: `ctx` came from OSMesaCreateContextExt and is destroyed only here.
        unsafe { osmesa::OSMesaDestroyContext(self.ctx.as_ptr()) }
    }
}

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
    /// geoms a frame (the arm and, drawn twice, its ghost). The model is copied, so the
    /// caller's stays untouched; its off-screen buffer is resized to the frame.
    pub fn new(
        model: &Model,
        width: usize,
        height: usize,
        max_geoms: usize,
    ) -> Result<Self, RenderError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(RenderError::Size { width, height });
        }
        let gl = GlContext::new(width, height)?;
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
        // context is current on this thread (GlContext::new). mjv_makeScene and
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
