//! One-time setup of the engine: the version check and MuJoCo's user warning and error hooks,
//! installed behind a `Once` the first time a model is loaded. No Rust panic ever unwinds
//! through MuJoCo's C frames.

use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::sync::Once;

use super::{ffi, MjError};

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
        // SAFETY: MuJoCo passes a NUL-terminated message that lives for the duration of the
        // call, as to `on_warning`.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    };
    eprintln!("error: MuJoCo fatal error: {text}");
    std::process::exit(FATAL_EXIT_CODE);
}

pub(super) fn take_last_warning() -> Option<String> {
    LAST_WARNING
        .try_with(|slot| slot.try_borrow_mut().ok().and_then(|mut slot| slot.take()))
        .ok()
        .flatten()
}

/// Checks the library version once and installs the warning/error hooks.
pub(super) fn init() -> Result<(), MjError> {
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

/// A `mj_version()` number as people write it: 222 → "2.2.2".
pub fn version_text(v: i32) -> String {
    format!("{}.{}.{}", v / 100, v / 10 % 10, v % 10)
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
