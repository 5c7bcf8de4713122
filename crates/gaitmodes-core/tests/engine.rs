//! Properties of the batch engine that hold for any input.

use gaitmodes_core::engine::{run_batch, run_batch_threads, status, Batch, RunConfig, Stats};
use gaitmodes_core::noise::initial_phases;
use gaitmodes_core::schedule::{Cursor, Schedule};
use gaitmodes_core::{Method, Params, DIM};
use ndarray::{s, Array2};
use proptest::prelude::*;

fn random_init(seed: u64, b: usize) -> Array2<f64> {
    let mut init = Array2::zeros((b, DIM));
    for j in 0..b {
        let ph = initial_phases(seed, j as u32);
        for i in 0..4 {
            init[[j, i]] = ph[i];
        }
    }
    init
}

/// Bit patterns, so that NaN padding compares equal to itself.
fn bits<'a>(a: impl IntoIterator<Item = &'a f64>) -> Vec<u64> {
    a.into_iter().map(|v| v.to_bits()).collect()
}

fn config(method: Method, n_steps: u64) -> RunConfig {
    RunConfig {
        method,
        dt: 0.01,
        n_steps,
        seed: 99,
        record: None,
        stats: Some(Stats {
            start: n_steps / 2,
            capacity: 64,
        }),
    }
}

#[test]
fn thread_count_and_split_do_not_change_bits() {
    let b = 10;
    let init = random_init(3, b);
    let ids: Vec<u64> = (0..b as u64).collect();
    let params = [Params {
        sigma: 0.05,
        ..Params::horse()
    }];
    let sched = [Schedule::constant(1.5)];
    let cfg = config(Method::Heun, 4000);
    let batch = Batch {
        params: &params,
        schedules: &sched,
        init: init.view(),
        ids: &ids,
    };
    let one = run_batch_threads(&batch, &cfg, 1).unwrap();
    let two = run_batch_threads(&batch, &cfg, 2).unwrap();
    assert_eq!(bits(&one.state), bits(&two.state));
    assert_eq!(bits(&one.touchdown), bits(&two.touchdown));
    assert_eq!(bits(&one.liftoff), bits(&two.liftoff));
    let tail = Batch {
        init: init.slice(s![4.., ..]),
        ids: &ids[4..],
        ..batch
    };
    let part = run_batch(&tail, &cfg).unwrap();
    assert_eq!(bits(&part.state), bits(one.state.slice(s![4.., ..])));
    assert_eq!(
        bits(&part.touchdown),
        bits(one.touchdown.slice(s![4.., .., ..]))
    );
    assert_eq!(
        bits(&part.stance_time),
        bits(one.stance_time.slice(s![4.., ..]))
    );
}

#[test]
fn paper_gaits_from_random_starts() {
    // Duty factor from the online stance time: walk ≈ 0.69, trot ≈ 0.60 (Fig. 1c-d).
    for (omega, duty) in [(0.7, 0.69), (1.5, 0.60)] {
        let init = random_init(1, 4);
        let cfg = config(Method::Euler, 1_000_000);
        let batch = Batch {
            params: &[Params::horse()],
            schedules: &[Schedule::constant(omega)],
            init: init.view(),
            ids: &[0, 1, 2, 3],
        };
        let out = run_batch(&batch, &cfg).unwrap();
        let window = 5000.0;
        for v in out.stance_time.iter() {
            assert!(
                (v / window - duty).abs() < 0.01,
                "omega {omega}: {}",
                v / window
            );
        }
    }
}

#[test]
fn non_finite_is_reported() {
    let init = random_init(1, 1);
    let p = Params {
        n: [[1e200; 3]; 4],
        ..Params::horse()
    };
    let out = run_batch(
        &Batch {
            params: &[p],
            schedules: &[Schedule::constant(1.0)],
            init: init.view(),
            ids: &[0],
        },
        &config(Method::Euler, 1000),
    )
    .unwrap();
    assert_eq!(out.status[0], status::NON_FINITE);
    assert!(out.fail_time[0] > 0.0 && out.fail_time[0] <= 10.0);
}

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let init = random_init(1, 2);
    let good = Batch {
        params: &[Params::horse()],
        schedules: &[Schedule::constant(1.0)],
        init: init.view(),
        ids: &[0, 1],
    };
    let cfg = config(Method::Euler, 100);
    assert!(run_batch(&good, &RunConfig { dt: 0.3, ..cfg },).is_err());
    assert!(run_batch(
        &good,
        &RunConfig {
            dt: f64::NAN,
            ..cfg
        }
    )
    .is_err());
    assert!(run_batch(&good, &RunConfig { n_steps: 0, ..cfg }).is_err());
    let bad = Params {
        k: [3.9, -1.0, 16.0],
        ..Params::horse()
    };
    assert!(run_batch(
        &Batch {
            params: &[bad],
            ..good
        },
        &cfg
    )
    .is_err());
    assert!(run_batch(&Batch { ids: &[0], ..good }, &cfg).is_err());
    let noisy = Params {
        sigma: 0.1,
        ..Params::horse()
    };
    let rk4 = RunConfig {
        method: Method::Rk4,
        ..cfg
    };
    assert!(run_batch(
        &Batch {
            params: &[noisy],
            ..good
        },
        &rk4
    )
    .is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn events_alternate_and_stance_fits_the_window(
        omega in 0.2f64..4.0, sigma in 0.0f64..0.2, seed in 0u64..1000,
    ) {
        let init = random_init(seed, 1);
        let n_steps = 20_000;
        let params = [Params { sigma, ..Params::camel() }];
        let out = run_batch(
            &Batch { params: &params, schedules: &[Schedule::constant(omega)], init: init.view(), ids: &[0] },
            &RunConfig { seed, ..config(Method::Euler, n_steps) },
        ).unwrap();
        let (t0, t1) = (100.0, 200.0);
        for i in 0..4 {
            let ntd = out.n_touchdown[[0, i]] as i64;
            let nlo = out.n_liftoff[[0, i]] as i64;
            prop_assert!((ntd - nlo).abs() <= 1);
            let st = out.stance_time[[0, i]];
            prop_assert!((0.0..=t1 - t0 + 1e-9).contains(&st));
            let td: Vec<f64> = out.touchdown.slice(s![0, i, ..]).iter().copied().filter(|v| v.is_finite()).collect();
            prop_assert!(td.windows(2).all(|w| w[0] < w[1]));
            prop_assert!(td.iter().all(|&t| (t0..=t1).contains(&t)));
        }
    }

    #[test]
    fn cursor_matches_binary_search(
        mut times in proptest::collection::vec(0.0f64..100.0, 1..8),
        values in proptest::collection::vec(-5.0f64..5.0, 8),
        probes in proptest::collection::vec(-10.0f64..110.0, 1..50),
    ) {
        times.sort_by(f64::total_cmp);
        times.dedup();
        let w = values[..times.len()].to_vec();
        let sched = Schedule::new(times, w).unwrap();
        let mut probes = probes;
        probes.sort_by(f64::total_cmp);
        let mut c = Cursor::default();
        for t in probes {
            prop_assert_eq!(c.at(&sched, t), sched.at(t));
        }
    }
}
