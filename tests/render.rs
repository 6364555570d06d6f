//! MuJoCo's renderer, headless (feature `render`): frames that show the arm where the camera's
//! own matrices put it, the ghost where q_des is, and videos ffprobe reads back.
#![cfg(feature = "render")]

use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use smfel::mujoco::render::{FreeCamera, GlBackend, RenderError, Renderer};
use smfel::mujoco::{Data, Model};
use smfel::video::{self, Sink, VideoError, VideoOptions};

const W: usize = 640;
const H: usize = 480;

fn two_link() -> Arc<Model> {
    Arc::new(Model::from_xml(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml")).unwrap())
}

/// Looking along +y at the shoulder from 3 m: the arm's x-z plane faces the camera.
fn side_view() -> FreeCamera {
    FreeCamera {
        lookat: [0.0, 0.0, 0.0],
        distance: 3.0,
        azimuth_deg: 90.0,
        elevation_deg: 0.0,
    }
}

fn pose(model: &Arc<Model>, q: [f64; 2]) -> Data {
    let mut d = Data::new(model.clone()).unwrap();
    d.qpos_mut().copy_from_slice(&q);
    d.forward().unwrap();
    d
}

fn pixel(frame: &[u8], (col, row): (f64, f64)) -> [u8; 3] {
    let (c, r) = (col.round() as usize, row.round() as usize);
    assert!(c < W && r < H, "({col}, {row}) is outside the frame");
    let i = (r * W + c) * 3;
    [frame[i], frame[i + 1], frame[i + 2]]
}

fn dark(p: [u8; 3]) -> bool {
    p.iter().all(|&v| v < 20)
}

/// The arm stretched along +x (q = 0): the projections of points on link 2 (orange, rgba 0.8
/// 0.5 0.3) and link 1 (blue, 0.3 0.5 0.8), from the renderer's own camera, land on pixels of
/// those colours; points off the arm land on the black background.
#[test]
fn the_arm_is_drawn_where_the_camera_projects_it() {
    let model = two_link();
    let mut r = Renderer::new(&model, W, H, 100).unwrap();
    r.set_free_camera(side_view());
    let mut d = pose(&model, [0.0, 0.0]);
    let frame = r.render(&mut d, None, 0.3, None).unwrap().to_vec();
    let cam = r.gl_camera();
    let at = |p: [f64; 3]| cam.project(p, W, H).expect("in front of the camera");
    // The end effector (the point mass of link 2, body 2's centre of mass) at (1, 0, 0).
    let tip = d.xipos()[2];
    assert!((tip[0] - 1.0).abs() < 1e-12 && tip[2].abs() < 1e-12);
    let on_link2 = pixel(&frame, at([0.9, 0.0, 0.0]));
    assert!(
        on_link2[0] > on_link2[2] + 40,
        "link 2 is orange: {on_link2:?}"
    );
    let on_link1 = pixel(&frame, at([0.25, 0.0, 0.0]));
    assert!(
        on_link1[2] > on_link1[0] + 40,
        "link 1 is blue: {on_link1:?}"
    );
    for off in [[0.5, 0.0, 0.5], [0.5, 0.0, -0.5], [-0.8, 0.0, 0.3]] {
        assert!(dark(pixel(&frame, at(off))), "background at {off:?}");
    }
    // Not blank, not all arm: the arm covers a small share of the frame.
    let lit = frame
        .chunks(3)
        .filter(|p| !dark([p[0], p[1], p[2]]))
        .count();
    assert!(lit > 500 && lit < W * H / 10, "{lit} lit pixels");
}

/// Another pose gives another frame; the same pose the same frame, bit for bit.
#[test]
fn two_poses_give_two_frames_and_one_pose_one() {
    let model = two_link();
    let mut r = Renderer::new(&model, W, H, 100).unwrap();
    r.set_free_camera(side_view());
    let a = r
        .render(&mut pose(&model, [0.0, 0.0]), None, 0.3, None)
        .unwrap()
        .to_vec();
    let b = r
        .render(&mut pose(&model, [-1.0, 0.5]), None, 0.3, None)
        .unwrap()
        .to_vec();
    let a2 = r
        .render(&mut pose(&model, [0.0, 0.0]), None, 0.3, None)
        .unwrap()
        .to_vec();
    assert_ne!(a, b);
    assert_eq!(a, a2);
}

/// The ghost (the desired pose) appears where q_des puts the arm: straight up, where the
/// frame without it is background.
#[test]
fn the_ghost_is_drawn_at_the_desired_pose() {
    let model = two_link();
    let mut r = Renderer::new(&model, W, H, 100).unwrap();
    r.set_free_camera(side_view());
    let mut d = pose(&model, [0.0, 0.0]);
    let mut up = pose(&model, [std::f64::consts::FRAC_PI_2, 0.0]);
    let plain = r.render(&mut d, None, 0.5, None).unwrap().to_vec();
    let with = r.render(&mut d, Some(&mut up), 0.5, None).unwrap().to_vec();
    let cam = r.gl_camera();
    let at = |p: [f64; 3]| cam.project(p, W, H).unwrap();
    for z in [0.3, 0.7] {
        let p = at([0.0, 0.0, z]);
        assert!(
            dark(pixel(&plain, p)),
            "no arm at z = {z} without the ghost"
        );
        assert!(!dark(pixel(&with, p)), "the ghost at z = {z}");
    }
    // The arm itself is still drawn, under or beside its ghost.
    assert!(!dark(pixel(&with, at([0.9, 0.0, 0.0]))));
}

#[test]
fn sizes_and_cameras_are_checked() {
    let model = two_link();
    assert!(matches!(
        Renderer::new(&model, 0, 10, 10),
        Err(RenderError::Size { .. })
    ));
    let mut r = Renderer::new(&model, 64, 48, 10).unwrap();
    assert!(matches!(
        r.set_model_camera("nope"),
        Err(RenderError::NoCamera(n)) if n == "nope"
    ));
    // A frame larger than the model's default off-screen buffer (640 × 480) is made.
    let mut big = Renderer::new(&model, 1280, 720, 10).unwrap();
    assert_eq!(big.size(), (1280, 720));
    let frame = big
        .render(&mut pose(&model, [0.0, 0.0]), None, 0.3, None)
        .unwrap();
    assert_eq!(frame.len(), 1280 * 720 * 3);
}

mod common;
use common::run as smfel;

fn short_run(dir: &Path) {
    let out = smfel(&[
        "run",
        "models/two_link.xml",
        "--duration",
        "0.5",
        "--no-baseline",
        "--no-plots",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `smfel render` writes an H.264 video in yuv420p of the asked size with duration × fps
/// frames, as ffprobe reads it back; PNG frames with --frames, as many.
#[test]
fn render_writes_a_video_ffprobe_reads_back() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    short_run(&run);
    let run_s = run.to_str().unwrap();
    let out = smfel(&[
        "render", run_s, "--width", "320", "--height", "240", "--fps", "20",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let video = run.join("video.mp4");
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,pix_fmt,nb_read_frames",
        ])
        .args(["-of", "csv=p=0"])
        .arg(&video)
        .output()
        .expect("ffprobe (Debian's ffmpeg, scripts/setup.sh)");
    let fields = String::from_utf8_lossy(&probe.stdout).trim().to_string();
    // 0.5 s at 20 fps: 10 frames.
    assert_eq!(fields, "h264,320,240,yuv420p,10");
    // A second render without --force is refused and leaves the video.
    let again = smfel(&["render", run_s, "--width", "320", "--height", "240"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("video.mp4"));
    // PNG frames, slowed down four times: 0.5 s × 10 fps × 4 = 20 frames.
    let frames = tmp.path().join("frames");
    let out = smfel(&[
        "render",
        run_s,
        "--width",
        "160",
        "--height",
        "120",
        "--fps",
        "10",
        "--speed",
        "0.25",
        "--frames",
        frames.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read_dir(&frames).unwrap().count(), 20);
}

#[test]
fn bad_renders_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    short_run(&run);
    let run_s = run.to_str().unwrap();
    let odd = smfel(&["render", run_s, "--width", "321"]);
    assert_eq!(odd.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&odd.stderr).contains("even"));
    let none = smfel(&["render", tmp.path().join("nothing").to_str().unwrap()]);
    assert_eq!(none.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&none.stderr).contains("trajectory.csv"));
    let span = smfel(&["render", run_s, "--from", "3", "--to", "2"]);
    assert_eq!(span.status.code(), Some(2));
    // Without ffmpeg on the PATH: one line naming the package, exit 1, no video.
    let no_ffmpeg = Command::new(env!("CARGO_BIN_EXE_smfel"))
        .args(["render", run_s, "--width", "64", "--height", "48"])
        .env("PATH", tmp.path())
        .output()
        .unwrap();
    assert_eq!(no_ffmpeg.status.code(), Some(1));
    let err = String::from_utf8_lossy(&no_ffmpeg.stderr);
    assert!(
        err.contains("ffmpeg not found") && err.contains("`ffmpeg`"),
        "{err}"
    );
    assert!(!run.join("video.mp4").exists());
}

/// The library path: frames seen by the callback are the ones counted, at duration × fps.
#[test]
fn the_frame_count_is_duration_times_fps() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    short_run(&run);
    let mut opts = VideoOptions::new(&run);
    opts.model = Some(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml").into());
    opts.width = 64;
    opts.height = 48;
    opts.fps = 40.0;
    let mut seen = 0;
    let report = video::render(&opts, &Sink::Discard, &AtomicBool::new(false), |_, f| {
        assert_eq!(f.len(), 64 * 48 * 3);
        seen += 1;
    })
    .unwrap();
    assert_eq!((report.frames, seen), (20, 20));
    let stop = AtomicBool::new(true);
    assert!(matches!(
        video::render(&opts, &Sink::Discard, &stop, |_, _| {}),
        Err(VideoError::Interrupted)
    ));
}

/// `smfel run --video` draws the run's video and its page shows it; a new run into the folder
/// without `--video` removes the old run's video, which no longer describes the folder.
#[test]
fn run_video_draws_after_the_run_and_a_new_run_removes_a_stale_video() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let dir_s = dir.to_str().unwrap();
    let base = [
        "run",
        "models/two_link.xml",
        "--duration",
        "0.3",
        "--no-baseline",
    ];
    let mut args = base.to_vec();
    args.extend(["--video", "--out", dir_s]);
    let out = smfel(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("video.mp4").is_file());
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(page.contains("<video"), "the page shows the video");
    let mut again = base.to_vec();
    again.extend(["--force", "--out", dir_s]);
    let out = smfel(&again);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        !dir.join("video.mp4").exists(),
        "a stale video stays behind"
    );
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(!page.contains("<video"));
}

/// The pixels of a PNG frame that are not the black background.
fn lit_pixels(path: &Path) -> usize {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf[..info.buffer_size()]
        .chunks(3)
        .filter(|p| p.iter().any(|&v| v > 40))
        .count()
}

/// `--gl egl`: a surfaceless EGL context draws the arm as OSMesa does (as many lit pixels,
/// within 10 %). Skipped, saying so, only when libEGL.so.1 cannot be opened at all.
#[test]
fn egl_draws_the_arm_as_osmesa_does() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    short_run(&run);
    let mut lit = Vec::new();
    for gl in ["osmesa", "egl"] {
        let frames = tmp.path().join(gl);
        let out = smfel(&[
            "render",
            run.to_str().unwrap(),
            "--gl",
            gl,
            "--width",
            "160",
            "--height",
            "120",
            "--to",
            "0.05",
            "--frames",
            frames.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        if gl == "egl" && err.contains("libEGL.so.1") && err.contains("cannot open") {
            eprintln!("SKIPPED egl_draws_the_arm_as_osmesa_does: {err}");
            return;
        }
        assert!(out.status.success(), "--gl {gl}: {err}");
        let said = String::from_utf8_lossy(&out.stdout);
        assert!(said.contains(&format!("{gl}: OpenGL ")), "{said}");
        lit.push(lit_pixels(&frames.join("frame-000000.png")));
    }
    assert!(lit[0] > 500, "the OSMesa frame is nearly blank: {lit:?}");
    let ratio = lit[1] as f64 / lit[0] as f64;
    assert!(
        (0.9..=1.1).contains(&ratio),
        "lit pixels osmesa/egl: {lit:?}"
    );
}

/// The OpenGL limits MuJoCo would die on are typed errors of one line naming the fix, seen
/// before MuJoCo touches the context: a frame larger than the context's largest buffer, an
/// OpenGL older than 1.5 (Mesa's `MESA_GL_VERSION_OVERRIDE`), a second backend in a process.
#[test]
fn gl_limits_are_typed_errors_naming_the_fix() {
    let model = two_link();
    // This process draws with OSMesa (every test of this file does).
    let _first = Renderer::new(&model, 64, 48, 10).unwrap();
    match Renderer::new(&model, 20_000, 100, 10) {
        Err(RenderError::BufferTooSmall {
            width: 20_000,
            height: 100,
            got_width,
            got_height,
        }) => assert!(
            (1280..20_000).contains(&got_width) && got_height >= 720,
            "{got_width}×{got_height}"
        ),
        other => panic!("expected BufferTooSmall, got {other:?}"),
    }
    assert!(matches!(
        Renderer::with_backend(&model, 64, 48, 10, GlBackend::Egl),
        Err(RenderError::OtherBackend {
            first: GlBackend::OsMesa,
            asked: GlBackend::Egl
        })
    ));

    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    short_run(&run);
    let frames = tmp.path().join("frames");
    let args = [
        "render",
        run.to_str().unwrap(),
        "--width",
        "20000",
        "--height",
        "100",
        "--frames",
        frames.to_str().unwrap(),
    ];
    common::assert_clean_error(
        &smfel(&args),
        2,
        &["smaller than the 20000×100 asked", "--width/--height"],
    );
    let old = common::smfel()
        .args(&args[..2])
        .args(["--frames", frames.to_str().unwrap()])
        .env("MESA_GL_VERSION_OVERRIDE", "1.4")
        .output()
        .unwrap();
    common::assert_clean_error(&old, 1, &["OpenGL 1.4", "too old", "1.5"]);
    assert!(!frames.exists(), "nothing drawn");
}

fn probe(video: &Path) -> String {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
        ])
        .args(["-of", "csv=p=0"])
        .arg(video)
        .output()
        .expect("ffprobe (Debian's ffmpeg, scripts/setup.sh)");
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Issue 21 item 3: `compare --video` draws each completed cell's video (640×360) and one grid
/// per scenario and seed with every controller's tile, and the cell's page shows its video.
#[test]
fn compare_video_draws_each_cell_and_a_grid_per_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cmp");
    let got = smfel(&[
        "compare",
        "models/two_link.xml",
        "--controllers",
        "pd,smc,smfel",
        "--scenarios",
        "nominal",
        "--seeds",
        "1",
        "--duration",
        "0.5",
        "--video",
        "--cell-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        got.status.success(),
        "{}",
        String::from_utf8_lossy(&got.stderr)
    );
    for c in ["pd", "smc", "smfel"] {
        let cell = out.join(format!("cells/nominal__{c}__seed1"));
        // 0.5 s at 30 fps: 15 frames.
        assert_eq!(probe(&cell.join("video.mp4")), "h264,640,360,15", "{c}");
        let page = std::fs::read_to_string(cell.join("report.html")).unwrap();
        assert!(page.contains("<video"), "{c}'s page shows no video");
    }
    // Three tiles in a 2 × 2 grid, the fourth black.
    let grid = out.join("videos/nominal__seed1.mp4");
    assert_eq!(probe(&grid), "h264,1280,720,15");
    let frame = tmp.path().join("last.png");
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-sseof", "-0.1", "-i"])
        .arg(&grid)
        .args(["-frames:v", "1"])
        .arg(&frame)
        .status()
        .unwrap();
    assert!(status.success());
    let img = png_rgb(&frame);
    let lit = |x0: usize, y0: usize| {
        (y0..y0 + 360)
            .flat_map(|y| (x0..x0 + 640).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                img[3 * (y * 1280 + x)..3 * (y * 1280 + x) + 3]
                    .iter()
                    .any(|&v| v > 40)
            })
            .count()
    };
    assert!(lit(0, 0) > 500 && lit(640, 0) > 500 && lit(0, 360) > 500);
    assert_eq!(lit(640, 360), 0, "the fourth tile is black");
}

fn png_rgb(path: &Path) -> Vec<u8> {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{path:?}");
    buf.truncate(info.buffer_size());
    buf
}
