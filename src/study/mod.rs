//! Studies made of many runs: parameter sweeps (`sandswim sweep`, with sharding for job arrays
//! and a merge of the shards' tables), the speed-against-accuracy ladder (`tradeoff`) and the
//! maps of where methods fail (`stability`); and the intruder experiment (`drag`), the drags
//! `calibrate-rft` fits to.

pub mod drag;
pub mod in_order;
pub mod rft_calibrate;
pub mod stability;
pub mod sweep;
pub mod tradeoff;
