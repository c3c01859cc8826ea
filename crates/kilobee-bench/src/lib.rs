//! Benchmarks of kilobee live in `benches/`; run them with
//! `cargo bench -p kilobee-bench`. This crate is kept out of the workspace's
//! default members so that `cargo test` does not build divan.
//!
//! - `meanfield`: stationary solves (target >= 10^6 per second per core) and
//!   crossover searches.
//! - `well_mixed`: cost of one step of the aggregated engine at N = 35 .. 10^9
//!   (target: within 2x across N) and of the per-agent engine (target >= 10^8
//!   agent-updates per second per core).
