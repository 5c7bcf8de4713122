//! `cargo bench -p gaitmodes-core`: trajectory-steps per second of the batch
//! engine (horse, ω = 1.5, dt = 0.01, statistics mode), per instruction set,
//! with and without noise, 1 and all threads. Median of 5 rounds.

use std::time::Instant;

use gaitmodes_core::engine::{run_batch_threads, Batch, RunConfig, Simd, Stats};
use gaitmodes_core::noise::initial_phases;
use gaitmodes_core::{Method, Params, Schedule, DIM};
use ndarray::Array2;

fn rate(b: usize, n_steps: u64, sigma: f64, threads: usize) -> f64 {
    rate_with(b, n_steps, sigma, threads, true)
}

fn rate_with(b: usize, n_steps: u64, sigma: f64, threads: usize, stats: bool) -> f64 {
    let mut init = Array2::zeros((b, DIM));
    for j in 0..b {
        let ph = initial_phases(1, j as u32);
        for i in 0..4 {
            init[[j, i]] = ph[i];
        }
    }
    let ids: Vec<u64> = (0..b as u64).collect();
    let params = [Params {
        sigma,
        ..Params::horse()
    }];
    let scheds = [Schedule::constant(1.5)];
    let batch = Batch {
        params: &params,
        schedules: &scheds,
        init: init.view(),
        ids: &ids,
    };
    let cfg = RunConfig {
        method: Method::Euler,
        dt: 0.01,
        n_steps,
        seed: 1,
        record: None,
        stats: stats.then_some(Stats {
            start: n_steps / 2,
            capacity: 64,
        }),
    };
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            let out = run_batch_threads(&batch, &cfg, threads).unwrap();
            std::hint::black_box(out.state[[0, 0]]);
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (b as f64 * n_steps as f64) / times[2]
}

fn main() {
    let simd = Simd::detect();
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    println!(
        "instruction set {simd:?} ({} lanes), {threads} threads available",
        simd.lanes()
    );
    println!(
        "{:>6} {:>6} {:>8} {:>14}",
        "B", "sigma", "threads", "traj-steps/s"
    );
    for (b, steps) in [(1usize, 200_000u64), (64, 20_000), (4096, 2_000)] {
        for sigma in [0.0, 0.05] {
            for th in [1, threads] {
                let r = rate(b, steps, sigma, th);
                println!("{b:>6} {sigma:>6} {th:>8} {r:>14.3e}");
            }
        }
    }
    println!("online events and statistics on vs off (B = 4096, all threads):");
    for sigma in [0.0, 0.05] {
        let on = rate_with(4096, 2_000, sigma, threads, true);
        let off = rate_with(4096, 2_000, sigma, threads, false);
        println!(
            "  sigma {sigma}: on {on:.3e}, off {off:.3e}, slowdown {:.1} %",
            100.0 * (off / on - 1.0)
        );
    }
}
