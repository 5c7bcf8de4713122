//! The horse's three gaits from the Rust API alone: `cargo run --release --example horse`.

use gaitmodes_core::engine::{run_batch, Batch, RunConfig, Stats};
use gaitmodes_core::{Method, Params, Schedule, DIM};
use ndarray::Array2;

fn main() {
    let mut init = Array2::zeros((1, DIM));
    init.row_mut(0)
        .slice_mut(ndarray::s![..4])
        .assign(&ndarray::arr1(&[0.3, 2.0, 4.1, 5.9]));
    let (dt, n_steps) = (0.01, 1_000_000u64);
    for omega in [0.7, 1.5, 3.0] {
        let cfg = RunConfig {
            method: Method::Euler,
            dt,
            n_steps,
            seed: 0,
            record: None,
            stats: Some(Stats {
                start: n_steps - 30_000,
                capacity: 256,
            }),
        };
        let out = run_batch(
            &Batch {
                params: &[Params::horse()],
                schedules: &[Schedule::constant(omega)],
                init: init.view(),
                ids: &[0],
            },
            &cfg,
        )
        .expect("valid input");
        let duty: Vec<String> = out
            .stance_time
            .row(0)
            .iter()
            .map(|s| format!("{:.2}", s / 300.0))
            .collect();
        let amp: Vec<String> = (0..3)
            .map(|x| format!("{:.3}", (out.mode_max[[0, x]] - out.mode_min[[0, x]]) / 2.0))
            .collect();
        println!("omega = {omega}: duty factor {duty:?}, mode amplitude P/T/B {amp:?}");
    }
}
