//! A fingerprint of every output bit of a fixed set of batch runs, for
//! checking that a change to the kernel keeps the numbers:
//!
//! ```text
//! cargo run --release --example output_bits > before.txt
//! # change the kernel
//! cargo run --release --example output_bits | diff before.txt -
//! GAITMODES_SIMD=generic cargo run --release --example output_bits | diff before.txt -
//! ```
//!
//! Each line is one configuration (σ, method) and a 64-bit FNV-1a hash of the
//! bit patterns of its final states, event rings, counts, stance times, mode
//! statistics and failure times: 203 trajectories (a remainder block
//! included), each with its own damping and ω (walks, trots, pace-like
//! transients and bounds), 5000 steps, events kept from step 2000 on.
//!
//! The hashes are committed in `tests/output_bits.txt`, and `cargo test`
//! (tests/output_bits.rs) compares them on every instruction set the CPU
//! has. Regenerate that file only in a commit whose fix must change the
//! numbers, and say which and why in the message:
//! `cargo run --release --example output_bits > tests/output_bits.txt`.

use gaitmodes_core::engine::{run_batch_on, Batch, RunConfig, Simd, Stats};
use gaitmodes_core::noise::initial_phases;
use gaitmodes_core::{Method, Params, Schedule, DIM};
use ndarray::Array2;

/// FNV-1a over 64-bit words.
fn fold(hash: &mut u64, words: impl Iterator<Item = u64>) {
    for w in words {
        *hash = (*hash ^ w).wrapping_mul(0x0000_0100_0000_01b3);
    }
}

fn main() {
    for line in fingerprints(Simd::detect()) {
        println!("{line}");
    }
}

/// One line per configuration: `sigma S METHOD: HASH`.
pub fn fingerprints(simd: Simd) -> Vec<String> {
    let mut lines = Vec::new();
    let b = 203;
    let mut init = Array2::zeros((b, DIM));
    for j in 0..b {
        let phases = initial_phases(3, j as u32);
        for (i, &p) in phases.iter().enumerate() {
            init[[j, i]] = p;
        }
    }
    let ids: Vec<u64> = (0..b as u64).collect();
    let runs = [
        (0.0, Method::Euler),
        (0.05, Method::Euler),
        (0.05, Method::Heun),
        (0.0, Method::Rk4),
        (0.2, Method::Heun),
    ];
    for (sigma, method) in runs {
        let params: Vec<Params> = (0..b)
            .map(|j| Params {
                sigma,
                gamma: [2.0, 1.8 + 0.001 * j as f64, 4.0],
                ..Params::horse()
            })
            .collect();
        let schedules: Vec<Schedule> = (0..b)
            .map(|j| Schedule::constant(0.3 + 0.015 * j as f64))
            .collect();
        let batch = Batch {
            params: &params,
            schedules: &schedules,
            init: init.view(),
            ids: &ids,
        };
        let cfg = RunConfig {
            method,
            dt: 0.01,
            n_steps: 5000,
            seed: 11,
            record: None,
            stats: Some(Stats {
                start: 2000,
                capacity: 16,
            }),
        };
        let out = run_batch_on(&batch, &cfg, simd).expect("valid configuration");
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        let floats = out
            .state
            .iter()
            .chain(out.touchdown.iter())
            .chain(out.liftoff.iter())
            .chain(out.stance_time.iter())
            .chain(out.mode_min.iter())
            .chain(out.mode_max.iter())
            .chain(out.mode_rms.iter())
            .chain(out.fail_time.iter());
        fold(&mut hash, floats.map(|v| v.to_bits()));
        fold(
            &mut hash,
            out.n_touchdown.iter().chain(out.n_liftoff.iter()).copied(),
        );
        fold(&mut hash, out.status.iter().map(|&s| s as u64));
        lines.push(format!("sigma {sigma:<4} {method:?}: {hash:016x}"));
    }
    lines
}
