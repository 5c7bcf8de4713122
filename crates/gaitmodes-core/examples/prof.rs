use gaitmodes_core::engine::{run_batch_threads, Batch, RunConfig, Stats};
use gaitmodes_core::noise::initial_phases;
use gaitmodes_core::{Method, Params, Schedule, DIM};
use ndarray::Array2;
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let b: usize = a[1].parse().unwrap();
    let steps: u64 = a[2].parse().unwrap();
    let sigma: f64 = a[3].parse().unwrap();
    let threads: usize = a[4].parse().unwrap();
    let stats = a.get(5).map(|s| s != "off").unwrap_or(true);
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
        n_steps: steps,
        seed: 1,
        record: None,
        stats: stats.then_some(Stats {
            start: steps / 2,
            capacity: 64,
        }),
    };
    let mut ts = vec![];
    let mut chk = 0.0;
    for _ in 0..5 {
        let t = Instant::now();
        let out = run_batch_threads(&batch, &cfg, threads).unwrap();
        ts.push(t.elapsed().as_secs_f64());
        chk = out.state[[0, 0]] + out.stance_time.sum();
    }
    ts.sort_by(f64::total_cmp);
    println!(
        "{:.3e} traj-steps/s  check {chk:.17e}",
        (b as f64 * steps as f64) / ts[2]
    );
}
