//! Studies made of many runs: parameter sweeps (`sandswim sweep`), with sharding for job
//! arrays and a merge of the shards' tables.

pub mod rft_calibrate;
pub mod sweep;
