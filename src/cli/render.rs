//! `smfel render RUN_DIR`: a video of a finished run (feature `render`).

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use super::common::{after_print, bad_input, error, install_stop_handler, print_out, STOP};
use super::exit;
use crate::experiment::REPORT_HTML;
use crate::mujoco::render::{GlBackend, RenderError};
use crate::output::OutputDir;
use crate::video::{self, Sink, VideoError, VideoOptions};

#[derive(Debug, Args)]
pub(super) struct RenderArgs {
    /// The run's folder (what `smfel run --out` wrote: trajectory.csv, summary.json).
    run_dir: PathBuf,
    /// The MJCF model (default: the one summary.json names, relative to this folder).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// Frame width (pixels, even).
    #[arg(long, default_value_t = 1280)]
    width: usize,
    /// Frame height (pixels, even).
    #[arg(long, default_value_t = 720)]
    height: usize,
    /// A camera of the model, by name (default: fitted to the arm over the shown part).
    #[arg(long, value_name = "NAME")]
    camera: Option<String>,
    /// First simulated second shown.
    #[arg(long, value_name = "S")]
    from: Option<f64>,
    /// Last simulated second shown.
    #[arg(long, value_name = "S")]
    to: Option<f64>,
    /// Simulated seconds per video second (0.25: four times slower).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Leave out the desired pose (the translucent ghost).
    #[arg(long)]
    no_ghost: bool,
    /// Write PNG frames into DIR instead of a video.
    #[arg(long, value_name = "DIR")]
    frames: Option<PathBuf>,
    /// Draw every frame and write nothing: the rate of the renderer alone (a benchmark;
    /// scripts/render.sh --bench).
    #[arg(long, conflicts_with_all = ["frames", "out"])]
    no_output: bool,
    /// The video file's folder (default: the run's folder); the file is video.mp4.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Overwrite an existing video.mp4.
    #[arg(long)]
    force: bool,
    /// The off-screen OpenGL context: osmesa (Mesa's, linked) or egl (surfaceless EGL,
    /// Debian's libegl1).
    #[arg(long, value_name = "osmesa|egl", default_value = "osmesa")]
    gl: GlBackend,
}

/// The file `smfel render` writes.
const VIDEO: &str = crate::experiment::VIDEO_MP4;

/// `smfel run --video`: the default video of the run just written into `run_dir`, drawn on
/// a `gl` context.
pub(super) fn after_run(run_dir: &Path, gl: GlBackend) -> u8 {
    render(RenderArgs {
        run_dir: run_dir.to_path_buf(),
        model: None,
        fps: 30.0,
        width: 1280,
        height: 720,
        camera: None,
        from: None,
        to: None,
        speed: 1.0,
        no_ghost: false,
        frames: None,
        no_output: false,
        out: None,
        force: true,
        gl,
    })
}

/// Rebuilds the run's `report.html` (when it has one and the video went beside it) so that it
/// shows the video.
/// Draws `video.mp4` into the finished run `run_dir` at `width` × `height` with `label` as the
/// overlay's first line and rebuilds its page, as `smfel render` does; the error as a line.
pub(super) fn cell_video(
    run_dir: &Path,
    label: (String, String),
    (width, height): (usize, usize),
    gl: GlBackend,
) -> Result<PathBuf, VideoError> {
    let opts = VideoOptions {
        width,
        height,
        gl,
        label: Some(label),
        ..VideoOptions::new(run_dir)
    };
    let mut out =
        OutputDir::open(run_dir, &[VIDEO], true).map_err(|e| VideoError::Encode(e.to_string()))?;
    let (_, staged) = out
        .create(VIDEO)
        .map_err(|e| VideoError::Encode(e.to_string()))?;
    video::render(&opts, &Sink::Mp4(staged), &STOP, |_, _| {})?;
    let path = out.path(VIDEO);
    out.finish()
        .map_err(|e| VideoError::Encode(e.to_string()))?;
    refresh_page(run_dir, &path).map_err(VideoError::Encode)?;
    Ok(path)
}

fn refresh_page(run_dir: &Path, video: &Path) -> Result<(), String> {
    let page_path = run_dir.join(REPORT_HTML);
    if !page_path.is_file() || video.parent() != Some(run_dir) {
        return Ok(());
    }
    let summary_path = run_dir.join("summary.json");
    let summary: serde_json::Value = std::fs::read_to_string(&summary_path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
        .map_err(|e| format!("{}: {e}", summary_path.display()))?;
    let page =
        crate::report::html::run_page(&summary, |name| std::fs::read(run_dir.join(name)).ok());
    let mut out = OutputDir::open(run_dir, &[REPORT_HTML], true).map_err(|e| e.to_string())?;
    let (mut file, _) = out.create(REPORT_HTML).map_err(|e| e.to_string())?;
    file.write_all(page.as_bytes())
        .and_then(|()| file.sync_all())
        .map_err(|e| format!("{}: {e}", page_path.display()))?;
    out.finish().map_err(|e| e.to_string())
}

pub(super) fn render(args: RenderArgs) -> u8 {
    if let Err(code) = install_stop_handler() {
        return code;
    }
    let opts = VideoOptions {
        run_dir: args.run_dir.clone(),
        model: args.model,
        fps: args.fps,
        width: args.width,
        height: args.height,
        camera: args.camera,
        from_s: args.from,
        to_s: args.to,
        speed: args.speed,
        ghost: !args.no_ghost,
        gl: args.gl,
        label: None,
    };
    let (out, sink) = match &args.frames {
        Some(dir) => (None, Sink::Png(dir.clone())),
        None if args.no_output => (None, Sink::Discard),
        None => {
            let dir = args.out.unwrap_or(args.run_dir);
            let out = match OutputDir::open(&dir, &[VIDEO], args.force) {
                Ok(o) => o,
                Err(e) => return bad_input(e),
            };
            (Some(out), Sink::Discard)
        }
    };
    let (mut out, sink) = match out {
        Some(mut out) => match out.create(VIDEO) {
            // ffmpeg writes the staged file by path; the handle is not needed.
            Ok((_, staged)) => (Some(out), Sink::Mp4(staged)),
            Err(e) => {
                error(e);
                return exit::OUTPUT;
            }
        },
        None => (None, sink),
    };
    let report = match video::render(&opts, &sink, &STOP, |_, _| {}) {
        Ok(r) => r,
        Err(e) => {
            error(&e);
            return match e {
                VideoError::Interrupted => exit::INTERRUPTED,
                VideoError::Options(_)
                | VideoError::Run { .. }
                | VideoError::Model { .. }
                | VideoError::Render(
                    RenderError::BufferTooSmall { .. }
                    | RenderError::Size { .. }
                    | RenderError::NoCamera(_),
                ) => exit::INPUT,
                VideoError::Render(_) | VideoError::Encode(_) => exit::FAILURE,
            };
        }
    };
    let target = match (out.take(), &sink) {
        (Some(out), _) => {
            let path = out.path(VIDEO);
            if let Err(e) = out.finish() {
                error(e);
                return exit::OUTPUT;
            }
            if let Err(e) = refresh_page(&opts.run_dir, &path) {
                error(e);
                return exit::OUTPUT;
            }
            path
        }
        (None, Sink::Png(dir)) => dir.clone(),
        (None, _) => PathBuf::from("nothing written (--no-output)"),
    };
    let printed = print_out(&format!(
        "{} frames ({}×{}, {:.3} to {:.3} s) in {:.1} s ({:.1} frames/s, {}): {}\n",
        report.frames,
        report.size.0,
        report.size.1,
        report.span_s.0,
        report.span_s.1,
        report.wall_s,
        report.frames_per_s,
        report.gl,
        target.display()
    ));
    after_print(printed, exit::OK)
}
