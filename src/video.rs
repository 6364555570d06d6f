//! `smfel render RUN_DIR`: a video of a finished run, drawn by MuJoCo's own renderer from the
//! run's `trajectory.csv` (feature `render`).
//!
//! Each frame takes the logged row nearest its time, sets the arm's joint angles `q` from it
//! (`mj_forward`), draws the arm and, as a translucent ghost of the same arm, the desired pose
//! `q_des`, with t, the phase (runs with `[[phases]]`) and |e| per joint in the top left
//! corner. The frames go to ffmpeg (a child process, raw RGB on its stdin) as H.264 in yuv420p,
//! which browsers play, or as PNG files.
//!
//! The camera is fitted to the arm's workspace over the shown part of the run: it looks at the
//! centre of every body's positions over the frames, from far enough that their bounding
//! sphere fills the frame's height, along +y (the x-z plane faces the viewer: the plane of the
//! shipped planar arms), from 20° above when the arm moves out of that plane. Or a camera of
//! the model, by name.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::mujoco::render::{FreeCamera, GlBackend, RenderError, Renderer};
use crate::mujoco::{Data, MjError, Model};

/// What `smfel render` draws, and where.
#[derive(Debug, Clone)]
pub struct VideoOptions {
    /// The run's folder (its `trajectory.csv` and `summary.json`).
    pub run_dir: PathBuf,
    /// The model; `None`: the one `summary.json` names.
    pub model: Option<PathBuf>,
    /// Frames per second of the video.
    pub fps: f64,
    /// Frame size (pixels; even, for yuv420p).
    pub width: usize,
    /// Frame size (pixels; even).
    pub height: usize,
    /// A camera of the model by name; `None`: fitted to the run.
    pub camera: Option<String>,
    /// First simulated second shown; `None`: the log's first row.
    pub from_s: Option<f64>,
    /// Last simulated second shown; `None`: the log's last row.
    pub to_s: Option<f64>,
    /// Simulated seconds per video second (0.25: four times slower).
    pub speed: f64,
    /// Draw the desired pose as a ghost.
    pub ghost: bool,
    /// The off-screen OpenGL context (OSMesa by default).
    pub gl: GlBackend,
    /// A first overlay line (name, value), e.g. ("controller", "smc") on a compare cell's
    /// video; `None`: none.
    pub label: Option<(String, String)>,
}

impl VideoOptions {
    /// The defaults of `smfel render` for `run_dir`: 30 fps, 1280 × 720, the fitted camera,
    /// the whole run at real speed, with the ghost.
    pub fn new(run_dir: impl Into<PathBuf>) -> Self {
        VideoOptions {
            run_dir: run_dir.into(),
            model: None,
            fps: 30.0,
            width: 1280,
            height: 720,
            camera: None,
            from_s: None,
            to_s: None,
            speed: 1.0,
            ghost: true,
            gl: GlBackend::OsMesa,
            label: None,
        }
    }
}

/// Where the frames go.
#[derive(Debug, Clone)]
pub enum Sink {
    /// An MP4 file (H.264, yuv420p) through ffmpeg.
    Mp4(PathBuf),
    /// PNG files `frame-000000.png`, … in a folder.
    Png(PathBuf),
    /// Nowhere (benchmarks, tests that look at the frames).
    Discard,
}

/// What a render did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VideoReport {
    /// Frames drawn.
    pub frames: usize,
    /// Simulated time of the first and last frame (s).
    pub span_s: (f64, f64),
    /// Frame size (pixels).
    pub size: (usize, usize),
    /// Wall-clock seconds spent, and frames drawn per second of it.
    pub wall_s: f64,
    /// Frames per wall-clock second.
    pub frames_per_s: f64,
    /// The OpenGL that drew them: backend, `GL_VERSION` and `GL_RENDERER`.
    pub gl: String,
}

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// A flag out of range.
    #[error("{0}")]
    Options(String),
    /// A file of the run could not be read or does not hold what a run writes.
    #[error("{}: {reason}", path.display())]
    Run {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The model.
    #[error("{}: {source}", path.display())]
    Model {
        /// The model file.
        path: PathBuf,
        /// What MuJoCo said.
        source: MjError,
    },
    /// The renderer.
    #[error("render: {0}")]
    Render(#[from] RenderError),
    /// ffmpeg is missing, failed, or a frame file could not be written.
    #[error("{0}")]
    Encode(String),
    /// SIGINT or SIGTERM: nothing was committed.
    #[error("interrupted: no video written")]
    Interrupted,
}

/// The columns of a run's log a video needs: t, and per joint q and q_des.
#[derive(Debug, Clone)]
pub struct Log {
    /// Time of each row (s).
    pub t: Vec<f64>,
    /// Joint angles, row-major (rows × dof).
    pub q: Vec<f64>,
    /// Desired joint angles, row-major.
    pub q_des: Vec<f64>,
    /// The phase index of each row (empty without `[[phases]]`).
    pub phase: Vec<u32>,
    /// Joints.
    pub dof: usize,
}

impl Log {
    /// Reads `trajectory.csv` at `path` by column name (`t`, `q1..`, `q_des1..`, `phase`).
    pub fn read(path: &Path) -> Result<Log, VideoError> {
        let err = |reason: String| VideoError::Run {
            path: path.to_path_buf(),
            reason,
        };
        let mut reader = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
        let header = reader.headers().map_err(|e| err(e.to_string()))?.clone();
        let find = |name: &str| header.iter().position(|h| h == name);
        let t = find("t").ok_or_else(|| err("no column `t`: not a trajectory.csv".into()))?;
        let mut q = Vec::new();
        let mut q_des = Vec::new();
        for j in 1.. {
            match (find(&format!("q{j}")), find(&format!("q_des{j}"))) {
                (Some(a), Some(b)) => {
                    q.push(a);
                    q_des.push(b);
                }
                _ => break,
            }
        }
        if q.is_empty() {
            return Err(err("no columns `q1` and `q_des1`".into()));
        }
        let phase = find("phase");
        let mut log = Log {
            t: Vec::new(),
            q: Vec::new(),
            q_des: Vec::new(),
            phase: Vec::new(),
            dof: q.len(),
        };
        for (i, row) in reader.records().enumerate() {
            let row = row.map_err(|e| err(e.to_string()))?;
            let num = |c: usize| -> Result<f64, VideoError> {
                row.get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .ok_or_else(|| err(format!("row {}: column {} is not a number", i + 2, c + 1)))
            };
            log.t.push(num(t)?);
            for &c in &q {
                log.q.push(num(c)?);
            }
            for &c in &q_des {
                log.q_des.push(num(c)?);
            }
            if let Some(c) = phase {
                log.phase.push(num(c)? as u32);
            }
        }
        if log.t.is_empty() {
            return Err(err("no rows: the run stopped before its first step".into()));
        }
        Ok(log)
    }

    /// The row nearest time `t_s` (rows are in time order).
    pub fn row_at(&self, t_s: f64) -> usize {
        let i = self.t.partition_point(|&t| t < t_s);
        if i == 0 {
            0
        } else if i == self.t.len() || t_s - self.t[i - 1] <= self.t[i] - t_s {
            i - 1
        } else {
            i
        }
    }

    fn q(&self, row: usize) -> &[f64] {
        &self.q[row * self.dof..(row + 1) * self.dof]
    }

    fn q_des(&self, row: usize) -> &[f64] {
        &self.q_des[row * self.dof..(row + 1) * self.dof]
    }
}

/// The model a run used: `summary.json`'s `model`, as the run named it (relative to the
/// folder the run was started from, which is taken to be this one).
pub fn model_of_run(run_dir: &Path) -> Result<PathBuf, VideoError> {
    let path = run_dir.join("summary.json");
    let err = |reason: String| VideoError::Run {
        path: path.clone(),
        reason,
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| err(format!("{e} (or give the model with --model)")))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| err(e.to_string()))?;
    value
        .get("model")
        .and_then(|m| m.as_str())
        .map(PathBuf::from)
        .ok_or_else(|| err("no key `model`".into()))
}

/// The frame times: from `from` to `to` every `speed / fps` simulated seconds,
/// (to − from) fps / speed of them (at least one).
pub fn frame_times(from: f64, to: f64, fps: f64, speed: f64) -> Vec<f64> {
    let n = (((to - from) * fps / speed).round() as usize).max(1);
    (0..n).map(|i| from + i as f64 * speed / fps).collect()
}

/// The free camera that keeps the moving arm in the frame over the `rows` of `log`, both the
/// logged and the desired poses: it looks at the centre of the box around every moving body's
/// frame and centre of mass and every moving geom's bounding sphere, from far enough that the
/// box's bounding sphere fits the narrower side of the frame with 10 % to spare.
pub fn fit_camera(
    data: &mut Data,
    log: &Log,
    rows: &[usize],
    fovy_deg: f64,
    aspect: f64,
) -> Result<FreeCamera, MjError> {
    let model = data.model().clone();
    let bodies = model.geom_bodyid().to_vec();
    let rbound = model.geom_rbound().to_vec();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut take = |p: &[f64; 3], r: f64| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k] - r);
            hi[k] = hi[k].max(p[k] + r);
        }
    };
    for &row in rows {
        for q in [log.q(row), log.q_des(row)] {
            data.qpos_mut()[..log.dof].copy_from_slice(q);
            data.forward()?;
            for (p, c) in data.xpos().iter().zip(data.xipos()).skip(1) {
                take(p, 0.0);
                take(c, 0.0);
            }
            for ((p, &body), &r) in data.geom_xpos().iter().zip(&bodies).zip(&rbound) {
                // Geoms of the world (a floor) do not move and would swamp the arm.
                if body > 0 {
                    take(p, r);
                }
            }
        }
    }
    let center = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let radius = (0.5 * (size[0].powi(2) + size[1].powi(2) + size[2].powi(2)).sqrt()).max(0.05);
    let spatial = size[1] > 0.25 * size[0].max(size[2]);
    let half = (0.5 * fovy_deg).to_radians().tan() * aspect.min(1.0);
    Ok(FreeCamera {
        lookat: center,
        distance: 1.1 * radius / half,
        azimuth_deg: if spatial { 120.0 } else { 90.0 },
        elevation_deg: if spatial { -20.0 } else { 0.0 },
    })
}

/// The scenario events a run's `summary.json` schedules, shown in the overlay.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Events {
    /// The payload's arrival time (s) and mass (kg).
    pub payload: Option<(f64, f64)>,
    /// The disturbance: its shape, its amplitude (N m, one number or one per joint, as the
    /// configuration gave it), when it starts and, when it ends, how long it lasts (s).
    pub disturbance: Option<(String, String, f64, Option<f64>)>,
}

impl Events {
    /// The events of `summary`'s `config.scenario` (none when it has no such table).
    pub fn of_summary(summary: &serde_json::Value) -> Events {
        let num = |p: &str| summary.pointer(p).and_then(serde_json::Value::as_f64);
        let payload = num("/config/scenario/payload/at_s").map(|at| {
            (
                at,
                num("/config/scenario/payload/mass_kg").unwrap_or(f64::NAN),
            )
        });
        let disturbance = num("/config/scenario/disturbance/start_s").map(|start| {
            let kind = summary
                .pointer("/config/scenario/disturbance/kind")
                .and_then(serde_json::Value::as_str)
                .unwrap_or("disturbance")
                .to_string();
            (
                kind,
                summary
                    .pointer("/config/scenario/disturbance/torque_nm")
                    .map_or_else(|| "?".to_string(), |v| v.to_string()),
                start,
                num("/config/scenario/disturbance/duration_s"),
            )
        });
        Events {
            payload,
            disturbance,
        }
    }

    /// The events of the run in `run_dir` (none when its `summary.json` cannot be read).
    pub fn of_run(run_dir: &Path) -> Events {
        std::fs::read_to_string(run_dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .map(|v| Events::of_summary(&v))
            .unwrap_or_default()
    }
}

/// The overlay text of a frame: (names, values).
fn overlay(
    log: &Log,
    row: usize,
    events: &Events,
    label: Option<&(String, String)>,
) -> (String, String) {
    let t = log.t[row];
    let (mut left, mut right) = match label {
        Some((name, value)) => (format!("{name}\n"), format!("{value}\n")),
        None => (String::new(), String::new()),
    };
    left.push('t');
    right.push_str(&format!("{t:.3} s"));
    if !log.phase.is_empty() {
        left.push_str("\nphase");
        right.push_str(&format!("\n{}", log.phase[row]));
    }
    if let Some((at, mass)) = events.payload {
        left.push_str("\npayload");
        right.push_str(&if t >= at {
            format!("\non ({mass} kg, since {at} s)")
        } else {
            format!("\narrives at {at} s")
        });
    }
    if let Some((kind, torque, start, duration)) = &events.disturbance {
        let end = duration.map_or(f64::INFINITY, |d| start + d);
        left.push_str("\ndisturbance");
        right.push_str(&if t >= *start && t < end {
            format!("\nON ({kind}, {torque} N m)")
        } else if t < *start {
            format!("\noff (on at {start} s)")
        } else {
            "\noff".to_string()
        });
    }
    for (j, (q, q_des)) in log.q(row).iter().zip(log.q_des(row)).enumerate() {
        left.push_str(&format!("\n|e{}|", j + 1));
        right.push_str(&format!("\n{:.2} mrad", 1e3 * (q_des - q).abs()));
    }
    (left, right)
}

fn check(opts: &VideoOptions) -> Result<(), VideoError> {
    let bad = |m: String| Err(VideoError::Options(m));
    if !(opts.fps.is_finite() && opts.fps > 0.0 && opts.fps <= 1000.0) {
        return bad(format!(
            "render: --fps must be in (0, 1000], got {}",
            opts.fps
        ));
    }
    if !(opts.speed.is_finite() && opts.speed > 0.0 && opts.speed <= 1000.0) {
        return bad(format!(
            "render: --speed must be in (0, 1000], got {}",
            opts.speed
        ));
    }
    let max = crate::mujoco::render::MAX_SIDE;
    if opts.width < 2 || opts.height < 2 || opts.width > max || opts.height > max {
        return bad(format!(
            "render: --width and --height must be 2 to {max} pixels, got {}×{}",
            opts.width, opts.height
        ));
    }
    if opts.width % 2 == 1 || opts.height % 2 == 1 {
        return bad(format!(
            "render: --width and --height must be even (H.264 in yuv420p), got {}×{}",
            opts.width, opts.height
        ));
    }
    for (flag, v) in [("--from", opts.from_s), ("--to", opts.to_s)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return bad(format!("render: {flag} must be a number of seconds"));
        }
    }
    Ok(())
}

/// ffmpeg reading `width × height` RGB frames at `fps` on its stdin, writing H.264 (yuv420p)
/// to `path`.
fn ffmpeg(path: &Path, width: usize, height: usize, fps: f64) -> Result<Child, VideoError> {
    Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo"])
        .args(["-pix_fmt", "rgb24", "-s", &format!("{width}x{height}")])
        .args(["-framerate", &format!("{fps}"), "-i", "-"])
        .args(["-c:v", "libx264", "-preset", "veryfast", "-crf", "20"])
        .args([
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
            "-f",
            "mp4",
        ])
        .arg(path)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| {
            VideoError::Encode(if e.kind() == std::io::ErrorKind::NotFound {
                "render: ffmpeg not found: install Debian's `ffmpeg` (scripts/setup.sh), or \
                 write PNG frames with --frames DIR"
                    .into()
            } else {
                format!("render: cannot start ffmpeg: {e}")
            })
        })
}

fn write_png(path: &Path, rgb: &[u8], width: usize, height: usize) -> Result<(), VideoError> {
    let err = |e: String| VideoError::Encode(format!("{}: {e}", path.display()));
    let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| err(e.to_string()))?;
    writer.write_image_data(rgb).map_err(|e| err(e.to_string()))
}

/// Renders the run of `opts` into `sink`; `on_frame(rgb)` sees every frame (top row first)
/// after it is drawn. Checks `stop` between frames. An MP4 is written to `path` as ffmpeg
/// produces it: the caller stages it (see `smfel render`).
pub fn render(
    opts: &VideoOptions,
    sink: &Sink,
    stop: &AtomicBool,
    mut on_frame: impl FnMut(usize, &[u8]),
) -> Result<VideoReport, VideoError> {
    check(opts)?;
    let log = Log::read(&opts.run_dir.join("trajectory.csv"))?;
    let model_path = match &opts.model {
        Some(m) => m.clone(),
        None => model_of_run(&opts.run_dir)?,
    };
    let model = Model::from_xml(&model_path).map_err(|source| VideoError::Model {
        path: model_path.clone(),
        source,
    })?;
    if model.nq() < log.dof {
        return Err(VideoError::Run {
            path: opts.run_dir.join("trajectory.csv"),
            reason: format!(
                "{} joints in the log, but {} has {} position coordinates",
                log.dof,
                model_path.display(),
                model.nq()
            ),
        });
    }
    let model = Arc::new(model);
    let mj = |source| VideoError::Model {
        path: model_path.clone(),
        source,
    };
    let mut data = Data::new(model.clone()).map_err(mj)?;
    let mut ghost = Data::new(model.clone()).map_err(mj)?;
    let first = log.t[0];
    let last = *log.t.last().unwrap_or(&first);
    let from = opts.from_s.unwrap_or(first).max(first);
    let to = opts.to_s.unwrap_or(last).min(last);
    if to < from {
        return Err(VideoError::Options(format!(
            "render: nothing to show between {from} s and {to} s (the log spans {first} to {last} s)"
        )));
    }
    let times = frame_times(from, to, opts.fps, opts.speed);
    let events = Events::of_run(&opts.run_dir);
    let rows: Vec<usize> = times.iter().map(|&t| log.row_at(t)).collect();
    let mut renderer = Renderer::with_backend(
        &model,
        opts.width,
        opts.height,
        4 * model.ngeom() + 64,
        opts.gl,
    )?;
    match &opts.camera {
        Some(name) => renderer.set_model_camera(name)?,
        None => {
            let aspect = opts.width as f64 / opts.height as f64;
            let camera =
                fit_camera(&mut data, &log, &rows, model.fovy_deg(), aspect).map_err(mj)?;
            renderer.set_free_camera(camera);
        }
    }
    let mut child = match sink {
        Sink::Mp4(path) => Some(ffmpeg(path, opts.width, opts.height, opts.fps)?),
        Sink::Png(dir) => {
            std::fs::create_dir_all(dir)
                .map_err(|e| VideoError::Encode(format!("{}: {e}", dir.display())))?;
            None
        }
        Sink::Discard => None,
    };
    let start = Instant::now();
    let mut result = Ok(());
    for (i, &row) in rows.iter().enumerate() {
        if stop.load(Ordering::SeqCst) {
            result = Err(VideoError::Interrupted);
            break;
        }
        data.qpos_mut()[..log.dof].copy_from_slice(log.q(row));
        let drawn = data.forward().map_err(mj).and_then(|()| {
            let ghost = if opts.ghost {
                ghost.qpos_mut()[..log.dof].copy_from_slice(log.q_des(row));
                ghost.forward().map_err(mj)?;
                Some(&mut ghost)
            } else {
                None
            };
            let (left, right) = overlay(&log, row, &events, opts.label.as_ref());
            Ok(renderer.render(&mut data, ghost, 0.3, Some((&left, &right)))?)
        });
        let rgb = match drawn {
            Ok(rgb) => rgb,
            Err(e) => {
                result = Err(e);
                break;
            }
        };
        on_frame(i, rgb);
        let written = match (sink, child.as_mut()) {
            (Sink::Mp4(_), Some(c)) => c
                .stdin
                .as_mut()
                .map_or(Ok(()), |s| s.write_all(rgb))
                .map_err(|e| VideoError::Encode(format!("render: ffmpeg stopped reading: {e}"))),
            (Sink::Png(dir), _) => write_png(
                &dir.join(format!("frame-{i:06}.png")),
                rgb,
                opts.width,
                opts.height,
            ),
            _ => Ok(()),
        };
        if let Err(e) = written {
            result = Err(e);
            break;
        }
    }
    let drawn_s = start.elapsed().as_secs_f64();
    if let Some(mut c) = child {
        drop(c.stdin.take());
        let output = c
            .wait_with_output()
            .map_err(|e| VideoError::Encode(format!("render: ffmpeg: {e}")))?;
        if result.is_ok() && !output.status.success() {
            let msg = String::from_utf8_lossy(&output.stderr);
            result = Err(VideoError::Encode(format!(
                "render: ffmpeg failed ({}): {}",
                output.status,
                msg.trim()
            )));
        }
    }
    result?;
    Ok(VideoReport {
        frames: rows.len(),
        span_s: (times[0], *times.last().unwrap_or(&times[0])),
        size: (opts.width, opts.height),
        wall_s: drawn_s,
        frames_per_s: rows.len() as f64 / drawn_s.max(1e-9),
        gl: {
            let info = renderer.gl_info();
            format!(
                "{}: OpenGL {} ({})",
                info.backend, info.version, info.renderer
            )
        },
    })
}

/// The columns of a grid of `n` tiles: the smallest c with c² ≥ n.
pub fn grid_columns(n: usize) -> usize {
    (1..=n.max(1)).find(|c| c * c >= n).unwrap_or(1)
}

/// Tiles the videos `inputs` (all of one size, e.g. one compare cell per controller) into one
/// video `out`, row by row in `grid_columns` columns, black where a row is short; a tile that
/// ends early keeps its last frame. ffmpeg's `xstack`, H.264 yuv420p.
pub fn grid(inputs: &[PathBuf], out: &Path) -> Result<(), VideoError> {
    if inputs.is_empty() {
        return Err(VideoError::Options("grid: no video to tile".into()));
    }
    let cols = grid_columns(inputs.len());
    let mut cmd = Command::new("ffmpeg");
    cmd.args(["-v", "error", "-y"]);
    for input in inputs {
        cmd.arg("-i").arg(input);
    }
    if inputs.len() > 1 {
        let layout: Vec<String> = (0..inputs.len())
            .map(|i| {
                let (r, c) = (i / cols, i % cols);
                let x = if c == 0 {
                    "0".to_string()
                } else {
                    vec!["w0"; c].join("+")
                };
                let y = if r == 0 {
                    "0".to_string()
                } else {
                    vec!["h0"; r].join("+")
                };
                format!("{x}_{y}")
            })
            .collect();
        cmd.args([
            "-filter_complex",
            &format!(
                "xstack=inputs={}:layout={}:fill=black",
                inputs.len(),
                layout.join("|")
            ),
        ]);
    }
    cmd.args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4"]);
    cmd.arg(out);
    let output = cmd.output().map_err(|e| {
        VideoError::Encode(format!(
            "grid: cannot start ffmpeg ({e}); install Debian's `ffmpeg` (scripts/setup.sh)"
        ))
    })?;
    if !output.status.success() {
        return Err(VideoError::Encode(format!(
            "grid: ffmpeg failed ({}): {}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_is_the_smallest_square_that_holds_the_tiles() {
        let cols: Vec<usize> = (1..=10).map(grid_columns).collect();
        assert_eq!(cols, [1, 2, 2, 2, 3, 3, 3, 3, 3, 4]);
    }

    #[test]
    fn the_overlay_says_when_the_payload_and_the_disturbance_act() {
        let summary = serde_json::json!({"config": {"scenario": {
            "payload": {"mass_kg": 4.0, "at_s": 1.5},
            "disturbance": {"kind": "step", "torque_nm": 20.0, "start_s": 1.0, "duration_s": 1.0},
        }}});
        let events = Events::of_summary(&summary);
        assert_eq!(events.payload, Some((1.5, 4.0)));
        let log = Log {
            t: vec![0.5, 1.2, 1.6, 2.5],
            q: vec![0.0; 4],
            q_des: vec![0.001; 4],
            phase: Vec::new(),
            dof: 1,
        };
        let right = |row| overlay(&log, row, &events, None).1;
        assert!(right(0).contains("arrives at 1.5 s") && right(0).contains("off (on at 1 s)"));
        assert!(right(1).contains("arrives at 1.5 s") && right(1).contains("ON (step, 20.0 N m)"));
        assert!(right(2).contains("on (4 kg, since 1.5 s)") && right(2).contains("ON (step"));
        assert!(right(3).contains("on (4 kg") && right(3).ends_with("1.00 mrad"));
        assert!(right(3).contains("\noff\n"));
        let per_joint = serde_json::json!({"config": {"scenario": {
            "disturbance": {"kind": "sinusoid", "torque_nm": [20.0, 5.0], "start_s": 0.0},
        }}});
        let events = Events::of_summary(&per_joint);
        assert!(overlay(&log, 3, &events, None)
            .1
            .contains("ON (sinusoid, [20.0,5.0] N m)"));
        let (left, _) = overlay(&log, 0, &Events::default(), None);
        assert_eq!(left, "t\n|e1|", "no scenario, no event lines");
        let label = ("controller".to_string(), "smc".to_string());
        let (left, right) = overlay(&log, 0, &Events::default(), Some(&label));
        assert_eq!(
            (left.as_str(), right.as_str()),
            ("controller\nt\n|e1|", "smc\n0.500 s\n1.00 mrad")
        );
    }
}
