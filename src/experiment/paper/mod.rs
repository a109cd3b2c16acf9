//! Reproducing the paper (Lei, Chen & Wisse 2017): Tables I–IV and Figs. 6 and 27 beside
//! the paper's own values, with physics added (`pcagrasp reproduce`, `pcagrasp experiment
//! experiments/table1.toml`).
//!
//! - [`config`]: a reproduction config (`experiments/{table1,...,fig27}.toml`), validated:
//!   objects, rig, fixed "paper views" and seeded views, planner overrides with
//!   `selection = "paper"`, noise, seeds and the paper's values.
//! - [`run`]: one job per (object, view): scan → plan → physics, sorted afterwards, in
//!   deterministic [`Shard`]s.
//! - [`rows`]: `rows.csv`, `curve.csv`, `timing.csv` (round-trip CSV).
//! - [`table`], [`plot`], [`readme`]: `table.md`, `timing.md`, the SVG line plots and
//!   `results/README.md` (pure functions of the rows).
//! - [`output`]: one run's folder, a shard's folder and the merge of shards into the same
//!   bytes as one run.

pub mod config;
mod error;
pub mod output;
pub mod plot;
pub mod readme;
pub mod rows;
pub mod run;
pub mod table;

pub use config::{PaperConfig, PaperKind, PlotKind, RawPaperConfig, Strategy};
pub use error::PaperError;
pub use output::{GitState, PaperFiles, TIMING_FILES, merge_shards, write_shard};
pub use readme::reproduce_readme;
pub use rows::{CurvePoint, Row, TimingRow};
pub use run::{Job, PaperRun, Shard, jobs, run_paper};

/// The reproduction configs `pcagrasp reproduce` runs, in the paper's order (file stems in
/// `experiments/`).
pub const REPRODUCE_CONFIGS: [&str; 6] = ["table1", "table2", "table3", "table4", "fig6", "fig27"];
