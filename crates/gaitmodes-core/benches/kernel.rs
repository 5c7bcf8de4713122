//! `cargo bench -p gaitmodes-core`: trajectory-steps per second of the batch
//! engine (horse, ω = 1.5, dt = 0.01, statistics mode), per instruction set,
//! with and without noise, 1 and all threads (median of 5 calls), and the
//! cost of online events and statistics (median of 9 alternating pairs).

use std::time::Instant;

use gaitmodes_core::engine::{run_batch_threads, Batch, RunConfig, Simd, Stats};
use gaitmodes_core::noise::initial_phases;
use gaitmodes_core::{Method, Params, Schedule, DIM};
use ndarray::Array2;

/// Median trajectory-steps per second over 5 calls (statistics mode).
fn rate(b: usize, n_steps: u64, sigma: f64, threads: usize) -> f64 {
    let mut times: Vec<f64> = (0..5)
        .map(|_| time_one(b, n_steps, sigma, threads, true))
        .collect();
    (b as f64 * n_steps as f64) / median(&mut times)
}

/// Seconds of one call, with or without online events and statistics.
fn time_one(b: usize, n_steps: u64, sigma: f64, threads: usize, stats: bool) -> f64 {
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
    let t = Instant::now();
    let out = run_batch_threads(&batch, &cfg, threads).unwrap();
    std::hint::black_box(out.state[[0, 0]]);
    t.elapsed().as_secs_f64()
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
    println!(
        "online events and statistics on vs off (B = 4096, 8000 steps, all threads, 9 alternating pairs):"
    );
    for sigma in [0.0, 0.05] {
        let (mut on, mut off, mut ratio) = (vec![], vec![], vec![]);
        for r in 0..9 {
            // Alternate which goes first, so slow drifts of the machine cancel.
            let (a, b) = if r % 2 == 0 {
                let a = time_one(4096, 8_000, sigma, threads, true);
                (a, time_one(4096, 8_000, sigma, threads, false))
            } else {
                let b = time_one(4096, 8_000, sigma, threads, false);
                (time_one(4096, 8_000, sigma, threads, true), b)
            };
            on.push(4096.0 * 8000.0 / a);
            off.push(4096.0 * 8000.0 / b);
            ratio.push(a / b);
        }
        println!(
            "  sigma {sigma}: on {:.3e}, off {:.3e}, median slowdown {:.1} % (pairs {:.0}..{:.0} %)",
            median(&mut on),
            median(&mut off),
            100.0 * (median(&mut ratio) - 1.0),
            100.0 * (ratio.iter().cloned().fold(f64::INFINITY, f64::min) - 1.0),
            100.0 * (ratio.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - 1.0),
        );
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
