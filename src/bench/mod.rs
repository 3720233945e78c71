//! Benchmarks (throughput, never pass/fail; the DEM's are in `medium::dem::bench`):
//! `robot`, the built-in robot alone in vacuum; `rft`, an RFT scene at a ladder of time steps
//! with η at each; `aba`, a minimal articulated-body step of the same chain, the floor a
//! multibody step could reach (bench only: runs use the rapier multibody).

pub mod aba;
pub mod cpu_time;
pub mod rft;
mod robot;

pub use robot::{bench_robot, RobotBenchReport};
