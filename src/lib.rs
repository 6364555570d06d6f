//! # smfel
//!
//! Sliding-mode feedback-error-learning neurocontrol of a two-link arm (Topalov et al.), with
//! MuJoCo 2.2 in the loop.
//!
//! Data flows one way: config → plant + controller → loop → records.
//!
//! * [`mujoco`]: the only module with `unsafe`; owning wrappers over `mjModel`/`mjData`.
//! * [`dynamics`]: the analytic arm, M(q), C(q, q̇) q̇, G(q), read from the MJCF.
//! * [`plant`]: the [`plant::Plant`] trait, [`plant::MujocoPlant`] and [`plant::AnalyticPlant`].
//! * [`check`]: analytic model against the engine.
#![forbid(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod check;
pub mod config;
pub mod control;
pub mod dynamics;
pub mod experiment;
pub mod mujoco;
pub mod plant;
pub mod plot;
pub mod record;
pub mod sim;
pub mod study;
pub mod trajectory;
