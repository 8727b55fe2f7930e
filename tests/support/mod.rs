//! Test support shared by integration tests.

pub mod episodes;
pub mod fake_llm;
pub mod files;
pub mod python;
#[cfg(feature = "record")]
pub mod rrd;
pub mod schema_random;
pub mod suites;
pub mod views;
