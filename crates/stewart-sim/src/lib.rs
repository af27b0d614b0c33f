//! # stewart-sim
//!
//! The plant integrated by a fixed-step RK4, closed control loops,
//! scenarios, metrics and MCAP output. The `stewart` CLI lives in
//! `src/bin/stewart/`.
