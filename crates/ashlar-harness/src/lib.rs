//! Checking pictures: metrics against a reference, golden verdicts, suites of scenes with
//! reports (HTML, JSON, JUnit), and error-against-time sweeps.

pub mod compare;
pub mod frames;
pub mod golden;
pub mod metrics;
pub mod partial;
pub mod reference_raster;
pub mod report;
pub mod run;
pub mod shard;
pub mod suite;
pub mod sweep;
pub mod sweep_partial;
