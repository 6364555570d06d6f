//! A surfaceless EGL context (feature `render`, `--gl egl`): Mesa's EGL on the
//! `EGL_PLATFORM_SURFACELESS_MESA` platform, no display and no window, current on the thread
//! that made it.
//!
//! `libEGL.so.1` (Debian's `libegl1`, with Mesa's `libegl-mesa0`) is opened at run time, not
//! linked, and opened with `RTLD_GLOBAL`: MuJoCo's OpenGL loader looks for
//! `eglGetProcAddress` among the process's global symbols before `OSMesaGetProcAddress`, and
//! it loads the GL functions once per process, from the first context it sees. So a process
//! draws with one backend only ([`super::render::GlBackend`]), and a build without EGL
//! installed still runs with OSMesa.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::mem::transmute;
use std::sync::OnceLock;

type EglBoolean = u32;
type EglDisplay = *mut c_void;
type EglConfig = *mut c_void;
type EglContext = *mut c_void;

const EGL_PLATFORM_SURFACELESS_MESA: u32 = 0x31DD;
const EGL_OPENGL_API: u32 = 0x30A2;
const EGL_NONE: i32 = 0x3038;
const EGL_RED_SIZE: i32 = 0x3024;
const EGL_GREEN_SIZE: i32 = 0x3023;
const EGL_BLUE_SIZE: i32 = 0x3022;
const EGL_ALPHA_SIZE: i32 = 0x3021;
const EGL_DEPTH_SIZE: i32 = 0x3025;
const EGL_STENCIL_SIZE: i32 = 0x3026;
const EGL_SURFACE_TYPE: i32 = 0x3033;
const EGL_PBUFFER_BIT: i32 = 0x0001;
const EGL_RENDERABLE_TYPE: i32 = 0x3040;
const EGL_OPENGL_BIT: i32 = 0x0008;
const RTLD_NOW: c_int = 2;
const RTLD_GLOBAL: c_int = 0x100;

extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlerror() -> *mut c_char;
}

type GetProcAddress = unsafe extern "C" fn(*const c_char) -> *mut c_void;
type GetPlatformDisplay = unsafe extern "C" fn(u32, *mut c_void, *const isize) -> EglDisplay;
type Initialize = unsafe extern "C" fn(EglDisplay, *mut i32, *mut i32) -> EglBoolean;
type BindApi = unsafe extern "C" fn(u32) -> EglBoolean;
type ChooseConfig =
    unsafe extern "C" fn(EglDisplay, *const i32, *mut EglConfig, i32, *mut i32) -> EglBoolean;
type CreateContext =
    unsafe extern "C" fn(EglDisplay, EglConfig, EglContext, *const i32) -> EglContext;
type MakeCurrent =
    unsafe extern "C" fn(EglDisplay, *mut c_void, *mut c_void, EglContext) -> EglBoolean;
type DestroyContext = unsafe extern "C" fn(EglDisplay, EglContext) -> EglBoolean;
type GetError = unsafe extern "C" fn() -> i32;

/// The EGL functions smfel calls, from `libEGL.so.1`.
struct Api {
    get_proc_address: GetProcAddress,
    get_platform_display: GetPlatformDisplay,
    initialize: Initialize,
    bind_api: BindApi,
    choose_config: ChooseConfig,
    create_context: CreateContext,
    make_current: MakeCurrent,
    destroy_context: DestroyContext,
    get_error: GetError,
}

// SAFETY: the struct holds only addresses of functions of a library that is never closed;
// EGL's functions may be called from any thread.
unsafe impl Send for Api {}
// SAFETY: as above; the struct is never written after it is made.
unsafe impl Sync for Api {}

/// The text of the last `dlerror`, or `what`.
fn dl_error(what: &str) -> String {
    // SAFETY: dlerror returns null or a NUL-terminated string valid until the next dl call on
    // this thread; it is copied at once.
    let e = unsafe { dlerror() };
    if e.is_null() {
        what.to_string()
    } else {
        // SAFETY: non-null, NUL-terminated (above).
        unsafe { CStr::from_ptr(e) }.to_string_lossy().into_owned()
    }
}

fn load() -> Result<Api, String> {
    // SAFETY: a NUL-terminated library name; loading libEGL runs its initialisers, which
    // have no preconditions. The handle is never closed, so the functions stay valid.
    let lib = unsafe { dlopen(c"libEGL.so.1".as_ptr(), RTLD_NOW | RTLD_GLOBAL) };
    if lib.is_null() {
        return Err(dl_error("libEGL.so.1 not found"));
    }
    let sym = |name: &CStr| -> Result<*mut c_void, String> {
        // SAFETY: `lib` is a live handle and `name` NUL-terminated.
        let p = unsafe { dlsym(lib, name.as_ptr()) };
        if p.is_null() {
            Err(format!("libEGL.so.1 has no {}", name.to_string_lossy()))
        } else {
            Ok(p)
        }
    };
    // SAFETY: each symbol is the EGL 1.5 function of that name, whose C signature (egl.h)
    // is the one it is cast to; a data pointer and a function pointer have one size here.
    unsafe {
        Ok(Api {
            get_proc_address: transmute::<*mut c_void, GetProcAddress>(sym(c"eglGetProcAddress")?),
            get_platform_display: transmute::<*mut c_void, GetPlatformDisplay>(sym(
                c"eglGetPlatformDisplay",
            )?),
            initialize: transmute::<*mut c_void, Initialize>(sym(c"eglInitialize")?),
            bind_api: transmute::<*mut c_void, BindApi>(sym(c"eglBindAPI")?),
            choose_config: transmute::<*mut c_void, ChooseConfig>(sym(c"eglChooseConfig")?),
            create_context: transmute::<*mut c_void, CreateContext>(sym(c"eglCreateContext")?),
            make_current: transmute::<*mut c_void, MakeCurrent>(sym(c"eglMakeCurrent")?),
            destroy_context: transmute::<*mut c_void, DestroyContext>(sym(c"eglDestroyContext")?),
            get_error: transmute::<*mut c_void, GetError>(sym(c"eglGetError")?),
        })
    }
}

/// `libEGL.so.1`'s functions, opened once per process.
fn api() -> Result<&'static Api, String> {
    static API: OnceLock<Result<Api, String>> = OnceLock::new();
    API.get_or_init(load).as_ref().map_err(Clone::clone)
}

/// An owned surfaceless EGL context of desktop OpenGL.
pub(super) struct Egl {
    api: &'static Api,
    display: EglDisplay,
    context: EglContext,
}

impl Egl {
    /// A new context, made current on this thread. The error says which step failed.
    pub(super) fn new() -> Result<Self, String> {
        let api = api()?;
        let step = |what: &str| {
            // SAFETY: eglGetError has no preconditions.
            let code = unsafe { (api.get_error)() };
            format!("{what} failed (EGL error 0x{code:04X})")
        };
        // SAFETY: the surfaceless platform takes the default (null) native display and no
        // attributes; the returned display is checked for null.
        let display = unsafe {
            (api.get_platform_display)(
                EGL_PLATFORM_SURFACELESS_MESA,
                std::ptr::null_mut(),
                std::ptr::null(),
            )
        };
        if display.is_null() {
            return Err(step("eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA)"));
        }
        let (mut major, mut minor) = (0, 0);
        // SAFETY: a display from eglGetPlatformDisplay; two writable ints.
        if unsafe { (api.initialize)(display, &mut major, &mut minor) } == 0 {
            return Err(step("eglInitialize"));
        }
        // SAFETY: a constant from egl.h.
        if unsafe { (api.bind_api)(EGL_OPENGL_API) } == 0 {
            return Err(step("eglBindAPI(EGL_OPENGL_API)"));
        }
        let attribs = [
            EGL_RED_SIZE,
            8,
            EGL_GREEN_SIZE,
            8,
            EGL_BLUE_SIZE,
            8,
            EGL_ALPHA_SIZE,
            8,
            EGL_DEPTH_SIZE,
            24,
            EGL_STENCIL_SIZE,
            8,
            EGL_SURFACE_TYPE,
            EGL_PBUFFER_BIT,
            EGL_RENDERABLE_TYPE,
            EGL_OPENGL_BIT,
            EGL_NONE,
        ];
        let mut config: EglConfig = std::ptr::null_mut();
        let mut found = 0;
        // SAFETY: an initialised display, an EGL_NONE-terminated attribute list, room for one
        // config and a writable count.
        let ok =
            unsafe { (api.choose_config)(display, attribs.as_ptr(), &mut config, 1, &mut found) };
        if ok == 0 || found < 1 {
            return Err(step("eglChooseConfig (RGBA8, depth 24, desktop OpenGL)"));
        }
        // SAFETY: a config of this display; no shared context; no attributes.
        let context = unsafe {
            (api.create_context)(display, config, std::ptr::null_mut(), std::ptr::null())
        };
        if context.is_null() {
            return Err(step("eglCreateContext"));
        }
        let egl = Egl {
            api,
            display,
            context,
        };
        if !egl.make_current() {
            return Err(step("eglMakeCurrent (no surface)"));
        }
        Ok(egl)
    }

    /// Makes the context current on this thread, without a surface.
    pub(super) fn make_current(&self) -> bool {
        // SAFETY: a live context of this display; surfaceless (EGL_KHR_surfaceless_context,
        // which Mesa's surfaceless platform has).
        unsafe {
            (self.api.make_current)(
                self.display,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                self.context,
            ) != 0
        }
    }

    /// The address of the OpenGL function `name` (null when there is none).
    pub(super) fn proc_address(&self, name: &CStr) -> *mut c_void {
        // SAFETY: a NUL-terminated name; eglGetProcAddress has no other precondition.
        unsafe { (self.api.get_proc_address)(name.as_ptr()) }
    }
}

impl Drop for Egl {
    fn drop(&mut self) {
        // SAFETY: the context was made in `new` and is destroyed only here, after it is no
        // longer current on this thread. The display stays initialised for the process (other
        // renderers may share it; EGL allows that).
        unsafe {
            (self.api.make_current)(
                self.display,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            );
            (self.api.destroy_context)(self.display, self.context);
        }
    }
}
