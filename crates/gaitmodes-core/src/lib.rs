//! # gaitmodes-core
//!
//! The body-coupled oscillator model of quadruped gait (Tero, Akiyama, Owaki,
//! Kano, Ishiguro, Kobayashi): four uncoupled leg phase oscillators that
//! interact only through three damped body modes (roll P, twist T, pitch B).
//!
//! This crate is pure Rust: the model ([`model`]), ω(t) schedules
//! ([`schedule`]), fixed-step integrators ([`integrate`]), counter-based noise
//! ([`noise`]) and a parallel batch engine with online touchdown / lift-off
//! events ([`engine`]). The Python package `gaitmodes` is a thin layer on top.
//!
//! ```
//! use gaitmodes_core::{engine::*, integrate::Method, model::Params, schedule::Schedule};
//! use ndarray::Array2;
//! // One horse at ω = 1.5 from all legs in stance (θ = 3π/2).
//! let mut init = Array2::zeros((1, 10));
//! for i in 0..4 { init[[0, i]] = 1.5 * std::f64::consts::PI; }
//! let cfg = RunConfig { method: Method::Euler, dt: 0.01, n_steps: 20_000, seed: 0,
//!                       record: None, stats: Some(Stats { start: 10_000, capacity: 64 }) };
//! let batch = Batch { params: &[Params::horse()], schedules: &[Schedule::constant(1.5)],
//!                     init: init.view(), ids: &[0] };
//! let out = run_batch(&batch, &cfg).unwrap();
//! assert_eq!(out.status[0], status::OK);
//! ```
//!
//! ## Building
//!
//! The SIMD kernel is inlined into one function per instruction set. In an
//! unoptimised build that function's stack frame is several MB, more than a
//! thread's stack, so a crate that depends on this one should optimise it even
//! in dev builds:
//!
//! ```toml
//! [profile.dev.package.gaitmodes-core]
//! opt-level = 3
//! ```
#![warn(missing_docs)]
// Index loops over legs and modes read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod control;
pub mod engine;
pub mod integrate;
mod kernel;
pub mod model;
pub mod noise;
pub mod orbit;
pub mod run;
pub mod schedule;
pub mod simd;
pub mod vmath;
pub mod window;

pub use engine::{run_batch, run_batch_threads, Batch, BatchOutput, Record, RunConfig, Stats};
pub use integrate::Method;
pub use model::{Params, DIM, LEGS, MODES};
pub use schedule::Schedule;
