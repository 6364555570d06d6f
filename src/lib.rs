//! # smfel
//!
//! Sliding-mode feedback-error-learning neurocontrol of robot arms, after the paper "Sliding
//! Mode Feedback-Error-Learning Neurocontrol Strategy for a Robot Manipulator" (equation numbers
//! in the docs are the paper's), with MuJoCo 2.2 in the loop. The paper's two-link arm is the
//! default; any serial chain of hinge joints with one torque motor each, read from an MJCF
//! file, runs the same way.
//!
//! Data flows one way, down this list; no module imports one listed after it:
//!
//! * [`mujoco`]: the only module with `unsafe`: error, hooks, model, data; owning wrappers
//!   over `mjModel`/`mjData` with typed index errors.
//! * [`robot`]: the serial chain read from a model: joints, frames, axes, inertias, motors.
//! * [`param`] and [`nonfinite`], two leaves: the values a config is made of (per-joint
//!   values, one range check, [`param::ConfigError`]); NaN and ±∞ in `summary.json` as
//!   `"NaN"`, `"inf"`, never `null`.
//! * [`dynamics`]: the [`dynamics::Dynamics`] trait; the paper arm's closed form and a general
//!   chain model (Newton–Euler, composite rigid body), and RK4.
//! * [`plant`]: the [`plant::Plant`] trait, MuJoCo and analytic plants, [`plant::any`] over them.
//! * [`scenario`]: hooks that act on the plant or on the signals, never inside a controller;
//!   one file per kind, with its default magnitudes.
//! * [`control`]: the [`control::Controller`] trait; one file per controller, owning its
//!   config table (PD, PID, SMC, computed torque, the integrator ablation); feedback-error
//!   learning [`control::fel::Fel`] over any [`control::fel::law::LearningLaw`] (the paper's
//!   sliding-mode law (10), its robust variants, the gradient law); [`control::any`].
//! * [`trajectory`]: references, the paper's (24) first.
//! * [`sim`]: the control loop and its [`sim::Observer`]s.
//! * [`log`]: the CSV and Arrow logs, the streaming metrics, the figures' recorder.
//! * [`config`]: TOML configuration in layers, validated with errors that name the key, bound
//!   to the arm's joints; [`config::registry`]: the controllers by name, what `sim.controller`
//!   accepts (a user's crate registers its own there).
//! * [`report`]: the Theorem 2.2 check, the paper's claims (by [`report::ClaimId`]),
//!   `summary.json`; each renders itself.
//! * [`output`]: the output folder: locked, staged, never written through a symlink.
//! * [`plot`]: the figures, one file per family: Fig. 4 and Fig. 5, the network, the sweep's
//!   heat map, the comparison, the long horizon.
//! * `video` (feature `render`): a run's video, drawn by MuJoCo's renderer headless from its
//!   `trajectory.csv` (`smfel render`).
//! * [`experiment`]: one run end to end (setup, observers, baseline, outputs), also for a
//!   user's controller instance ([`experiment::run_controller`]).
//! * [`study`]: one engine (cells → outcomes) under parameter sweeps, shards and merges,
//!   [`compare`] (controllers × scenarios × seeds) and [`check`] (the analytic model against
//!   the engine); [`bench`](mod@bench): what each part of a run costs next to `mj_step`.
//! * `cli` (feature `cli`): the command line, one file per command, exit codes mapped once;
//!   `smfel::cli::main()` is the whole `smfel` binary, for a crate that wants the same front
//!   end with its own controllers registered.
//!
//! Features: `cli` (default) builds the `smfel` binary, the `cli` module and its command-line
//! crates (clap, indicatif, ctrlc); a library user can turn it off with `default-features = false`.
//! `render` (default) links Mesa's off-screen OpenGL (`libosmesa6-dev`) for MuJoCo's renderer:
//! [`mujoco::render`] and `video`.
//!
//! Environment: `MUJOCO_INCLUDE_DIR`, `MUJOCO_LIB_DIR` (build time, see `build.rs`) and
//! `SMFEL_FONT` (a TTF file for the figures).
//!
//! **MuJoCo's fatal errors end the process.** MuJoCo cannot continue after `mju_error` (for
//! example when its stack overflows). smfel installs hooks the first time a model is loaded:
//! warnings are captured and returned as errors, and a fatal error prints one line to stderr
//! and exits the process with code [`mujoco::FATAL_EXIT_CODE`] (5) — also in a program that
//! uses smfel as a library. No Rust panic ever unwinds through MuJoCo's C frames.
//!
//! Re-exports [`nalgebra`], whose vectors appear in the public API.
#![deny(unsafe_code)]
#![forbid(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub use nalgebra;

pub mod bench;
#[cfg(feature = "cli")]
pub mod cli;
pub mod config;
pub mod control;
pub mod dynamics;
pub mod experiment;
pub mod log;
#[allow(unsafe_code)] // the one module that talks to C
pub mod mujoco;
pub mod nonfinite;
pub mod output;
pub mod param;
pub mod plant;
pub mod plot;
pub mod report;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod study;
/// `smfel check`, now [`study::check`]; kept at its old path.
pub use study::check;
/// `smfel compare`, now [`study::compare`]; kept at its old path.
pub use study::compare;
pub mod trajectory;
#[cfg(feature = "render")]
pub mod video;
