#![doc = include_str!("../README.md")]
//!
//! Data flows one way: [`objects`] → [`sensor`] → [`cloud`] → [`planner`] → [`sim`]
//! → [`experiment`]. A module uses only those before it.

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
