//! Checking pictures: metrics against a reference, golden-image verdicts.

pub mod compare;
pub mod golden;
pub mod metrics;
