#![doc = include_str!("../README.md")]
//!
//! # Layers
//!
//! [`geom`] → [`report`] → [`files`] → [`objects`] → [`cloud`] → [`sensor`] →
//! [`planner`] → [`sim`] → [`experiment`] → the binary (`src/bin/pcagrasp/`): a module uses only
//! those before it. Data flows objects → sensor → cloud → planner → sim →
//! results; `cloud` comes before `sensor` because the sensor produces a
//! [`Cloud`], and the planner never sees the simulated objects or physics.

pub mod cloud;
pub mod experiment;
pub mod files;
pub mod geom;
pub mod objects;
pub mod planner;
pub mod report;
pub mod sensor;
pub mod sim;

pub use cloud::{Cloud, CloudFrame};
pub use planner::{Grasp, PlannerParams};
