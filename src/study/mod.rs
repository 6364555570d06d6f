//! Studies: many full runs, each in its own folder, in parallel, and their tables.
//!
//! * [`engine`]: cells → outcomes, shared by every study: the parallel runs, panics caught,
//!   signals, the folders refused up front, a [`CellStatus`] per cell, the table writers.
//! * [`sweep`](mod@sweep) (`smfel sweep`): one run per point of a grid of config keys, its
//!   [`points`], and at [`scale`]: random search, shards and their merge.
//! * [`compare`] (`smfel compare`): controllers × scenarios × seeds, the benchmark tables.
//! * [`budget`]: a study's run time, estimated before it starts, and its limit.
//! * [`check`] (`smfel check`): the analytic model against the engine.
//!
//! Everything of the sweep is also here, at the paths it had before the split
//! (`smfel::study::sweep`, `smfel::study::SweepOptions`, …).

pub mod budget;
pub mod check;
pub mod compare;
pub mod engine;
pub mod points;
pub mod scale;
pub mod sweep;

pub use self::engine::CellStatus;
pub use self::points::{
    folder_names, grid_points, point_count, point_folder_names, seed_values, sweep_points, Point,
    SweepAxis, SweepPoints,
};
pub use self::scale::{merge, RandomRange, RandomSearch, Shard, ShardInfo};
pub use self::sweep::{
    sweep, sweep_columns, sweep_observed, sweep_with, sweep_within, PointError, PointFailure,
    SweepError, SweepOptions, SweepReport, SweepRow, MAX_POINTS, SEED_KEY, SKIPPED, SWEEP_CSV,
    SWEEP_HEATMAP_PNG,
};
