//! Monte Carlo: applying dispersions to a mission ([`apply`]), flying batches of dispersed runs
//! ([`batch`]) and their statistics ([`stats`]). The dispersion types and their sampling are
//! [`crate::dispersion`], which knows nothing of missions.

pub mod apply;
pub mod batch;
#[cfg(feature = "lanes")]
pub mod lanes;
pub mod merge;
pub mod parquet;
pub mod records;
pub mod shard;
pub mod sobol;
pub mod stats;
