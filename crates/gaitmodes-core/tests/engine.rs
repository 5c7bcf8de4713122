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
    // 37 trajectories: full blocks and single lanes on every instruction set
    // (blocks of 16, 8 or 4); the tail from trajectory 4 on puts every
    // trajectory in a different block, or a block instead of a single lane.
    let b = 37;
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
    for threads in [2, 3] {
        let other = run_batch_threads(&batch, &cfg, threads).unwrap();
        assert_eq!(bits(&one.state), bits(&other.state));
        assert_eq!(bits(&one.touchdown), bits(&other.touchdown));
        assert_eq!(bits(&one.liftoff), bits(&other.liftoff));
        assert_eq!(bits(&one.mode_rms), bits(&other.mode_rms));
    }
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
    // Stance fraction from the online stance time against the limit cycles
    // of the equations (tests/reference.py integrates them with scipy's
    // DOP853 at rtol 1e-10): the walk's legs 0.6912 and 0.6957 (fore and
    // hind, or hind and fore in the mirror-image walk), the trot's 0.6024.
    // Euler at dt = 0.01 is 2e-4 off (its first-order error); the paper
    // quotes 0.69 and 0.61.
    for (omega, duties) in [(0.7, [0.6912, 0.6957]), (1.5, [0.6024, 0.6024])] {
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
            let duty = v / window;
            assert!(
                duties.iter().any(|d| (duty - d).abs() < 1e-3),
                "omega {omega}: {duty}"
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

/// Steps of plain Euler (`Params::drift`, libm) until the state is not finite.
fn first_non_finite_step(p: &Params, omega: f64, y0: &[f64], dt: f64, n: u64) -> Option<u64> {
    let mut y: [f64; DIM] = y0.try_into().unwrap();
    let mut dy = [0.0; DIM];
    for step in 1..=n {
        p.drift(omega, &y, &mut dy);
        for j in 0..DIM {
            y[j] += dt * dy[j];
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Some(step);
        }
    }
    None
}

#[test]
fn failure_time_is_the_first_non_finite_step() {
    // Lanes whose phases go non-finite while the body modes are still finite,
    // between healthy lanes of the same block: at step 3 (`inf`: couplings of
    // 10²⁰⁰), or at step 1 (`nan`: the two terms of N_LF overflow with
    // opposite signs from body modes that start at ±10¹⁵⁰; NaN in the
    // reference, −∞ through the engine's fused multiply-add). And lanes whose
    // body mode goes first (`body`: a roll coupling of 10³⁰⁸ on every leg,
    // all in mid-swing, overflows μ̈_P at step 1 while the phases stay
    // finite until step 3, when μ_P has reached them): the failure is the
    // body's, at step 1. Every SIMD path runs them (blocks of 16, 8 or 4 and
    // single lanes).
    let b = 25;
    let mut init = random_init(4, b);
    let a = 1e200;
    let inf = Params {
        n: [[a; 3]; 4],
        ..Params::horse()
    };
    let nan = Params {
        n: [[a, a, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]],
        ..Params::horse()
    };
    let body = Params {
        n: [[1e308, 0.0, 0.0]; 4],
        ..Params::horse()
    };
    let (params, expect): (Vec<Params>, Vec<Option<u64>>) = (0..b)
        .map(|j| match j % 5 {
            1 => (inf, Some(3)),
            3 => (nan, Some(1)),
            4 => (body, Some(1)),
            _ => (Params::horse(), None),
        })
        .unzip();
    for j in (3..b).step_by(5) {
        init[[j, 4]] = 1e150;
        init[[j, 5]] = -1e150;
    }
    for j in (4..b).step_by(5) {
        for i in 0..4 {
            init[[j, i]] = std::f64::consts::FRAC_PI_2;
        }
        init[[j, 4]] = 0.0;
    }
    let scheds = vec![Schedule::constant(1.5); b];
    let ids: Vec<u64> = (0..b as u64).collect();
    let cfg = config(Method::Euler, 200);
    let out = run_batch(
        &Batch {
            params: &params,
            schedules: &scheds,
            init: init.view(),
            ids: &ids,
        },
        &cfg,
    )
    .unwrap();
    for j in 0..b {
        let y0 = init.row(j).to_vec();
        let want = first_non_finite_step(&params[j], 1.5, &y0, cfg.dt, 200);
        assert_eq!(want, expect[j], "lane {j}: the reference");
        if j % 5 == 4 {
            // The reference's first failure is the body's (phases still finite).
            let mut y: [f64; DIM] = y0.clone().try_into().unwrap();
            let mut dy = [0.0; DIM];
            params[j].drift(1.5, &y, &mut dy);
            y.iter_mut().zip(dy).for_each(|(v, d)| *v += cfg.dt * d);
            assert!(y[..4].iter().all(|v| v.is_finite()) && !y[7].is_finite());
        }
        if let Some(step) = want {
            assert_eq!(out.status[j], status::NON_FINITE, "lane {j}");
            assert_eq!(out.fail_time[j], step as f64 * cfg.dt, "lane {j}");
        } else {
            assert_eq!(out.status[j], status::OK, "lane {j}");
            assert!(out.fail_time[j].is_nan());
        }
    }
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

#[test]
fn a_step_error_names_the_first_offending_trajectory() {
    // The step limit is checked once per distinct (damping, stiffness, noise):
    // the error must still name the first trajectory that breaks it.
    use gaitmodes_core::model::ModelError;
    let b = 6;
    let init = random_init(2, b);
    let stiff = Params {
        k: [3.9, 4.0, 800.0],
        ..Params::horse()
    };
    let noisy = Params {
        sigma: 0.1,
        ..Params::horse()
    };
    let name = |params: &[Params], method: Method| {
        let scheds = vec![Schedule::constant(1.5); b];
        let ids: Vec<u64> = (0..b as u64).collect();
        let batch = Batch {
            params,
            schedules: &scheds,
            init: init.view(),
            ids: &ids,
        };
        match run_batch(
            &batch,
            &RunConfig {
                method,
                ..config(method, 10)
            },
        ) {
            Err(ModelError::Param { name, .. }) => name,
            other => panic!("expected a parameter error, got {other:?}"),
        }
    };
    let h = Params::horse();
    // Euler at dt = 0.01 is unstable for k_B = 800 with γ_B = 4 (limit γ/k = 0.005).
    assert_eq!(
        name(&[h, h, stiff, h, stiff, h], Method::Euler),
        "dt (trajectory 2)"
    );
    // RK4 refuses noise: the first noisy row, after rows sharing its modes.
    assert_eq!(
        name(&[h, h, h, noisy, noisy, h], Method::Rk4),
        "sigma (trajectory 3)"
    );
}

#[test]
fn a_phase_that_jumps_a_thousand_half_cycles_in_a_step_fails() {
    // ω = 4·10⁵ at dt = 0.01 moves a phase 4000 rad (1273 half-cycles) a
    // step: no solution of anything, counted as a failure at that step. At
    // 2·10⁵ (637 half-cycles) the run goes on, every crossing counted.
    let init = random_init(6, 2);
    for (omega, fails) in [(4e5, true), (2e5, false)] {
        let out = run_batch(
            &Batch {
                params: &[Params::horse()],
                schedules: &[Schedule::constant(omega)],
                init: init.view(),
                ids: &[0, 1],
            },
            &RunConfig {
                stats: Some(Stats {
                    start: 0,
                    capacity: 4,
                }),
                ..config(Method::Euler, 5)
            },
        )
        .unwrap();
        for j in 0..2 {
            if fails {
                assert_eq!(out.status[j], status::NON_FINITE, "{omega}");
                assert_eq!(out.fail_time[j], 0.01, "{omega}");
            } else {
                assert_eq!(out.status[j], status::OK, "{omega}");
                // 5 steps of about 2000 rad: about 1600 touchdowns per leg.
                let n = out.n_touchdown[[j, 0]];
                assert!((1500..1700).contains(&n), "{n}");
            }
        }
    }
}

#[test]
fn without_statistics_or_event_rings() {
    // No window: no events, no counts, mode statistics NaN. A window with
    // rings of 0: exact counts and stance times, no event kept.
    let init = random_init(8, 3);
    let batch = Batch {
        params: &[Params::horse()],
        schedules: &[Schedule::constant(1.5)],
        init: init.view(),
        ids: &[0, 1, 2],
    };
    let none = run_batch(
        &batch,
        &RunConfig {
            stats: None,
            ..config(Method::Euler, 4000)
        },
    )
    .unwrap();
    assert_eq!(none.touchdown.shape(), &[3, 4, 0]);
    assert!(none.n_touchdown.iter().all(|&n| n == 0));
    assert!(none.stance_time.iter().all(|&t| t == 0.0));
    for a in [&none.mode_min, &none.mode_max, &none.mode_rms] {
        assert!(a.iter().all(|v| v.is_nan()));
    }
    let counted = run_batch(
        &batch,
        &RunConfig {
            stats: Some(Stats {
                start: 2000,
                capacity: 0,
            }),
            ..config(Method::Euler, 4000)
        },
    )
    .unwrap();
    let kept = run_batch(&batch, &config(Method::Euler, 4000)).unwrap();
    assert_eq!(counted.touchdown.shape(), &[3, 4, 0]);
    assert_eq!(counted.n_touchdown, kept.n_touchdown);
    assert_eq!(counted.n_liftoff, kept.n_liftoff);
    assert_eq!(bits(&counted.stance_time), bits(&kept.stance_time));
    assert!(kept.n_touchdown.iter().all(|&n| n >= 2));
    assert_eq!(bits(&counted.state), bits(&none.state));
}

mod continued {
    use super::*;
    use gaitmodes_core::engine::{
        run_batch_from, BatchOutput, Carried, Carry, Origin, Record, Simd, Start,
    };

    fn cfg(method: Method, n_steps: u64, w0: u64, capacity: usize, rec: u64) -> RunConfig {
        RunConfig {
            method,
            dt: 0.02,
            n_steps,
            seed: 7,
            record: Some(Record {
                start: rec,
                every: 3,
            }),
            stats: Some(Stats {
                start: w0,
                capacity,
            }),
        }
    }

    fn same(a: &BatchOutput, b: &BatchOutput) {
        assert_eq!(bits(&a.state), bits(&b.state));
        assert_eq!(bits(&a.touchdown), bits(&b.touchdown));
        assert_eq!(bits(&a.liftoff), bits(&b.liftoff));
        assert_eq!(a.n_touchdown, b.n_touchdown);
        assert_eq!(a.n_liftoff, b.n_liftoff);
        assert_eq!(bits(&a.stance_time), bits(&b.stance_time));
        for (x, y) in [
            (&a.mode_min, &b.mode_min),
            (&a.mode_max, &b.mode_max),
            (&a.mode_rms, &b.mode_rms),
        ] {
            assert_eq!(bits(x), bits(y));
        }
        assert_eq!(a.status, b.status);
        assert_eq!(bits(&a.window_t0), bits(&b.window_t0));
        let (ma, mb) = (a.measures.as_ref().unwrap(), b.measures.as_ref().unwrap());
        assert_eq!(bits(&ma.phase_lag), bits(&mb.phase_lag));
        assert_eq!(bits(&ma.duty_factor), bits(&mb.duty_factor));
        assert_eq!(bits(&a.carry), bits(&b.carry));
    }

    /// A run split at any step, its window begun before or after the split,
    /// with noise or a ramp, rings that overflow or not, on every instruction
    /// set: the second part gives the bits of the whole run.
    #[test]
    fn a_run_continued_equals_one_run() {
        let b = 21; // full blocks and single lanes
        let init = random_init(11, b);
        let ids: Vec<u64> = (0..b as u64).collect();
        let noisy = [Params {
            sigma: 0.1,
            ..Params::camel()
        }];
        let plain = [Params::horse()];
        let ramp = [Schedule::new(vec![0.0, 60.0], vec![0.5, 2.5]).unwrap()];
        let flat = [Schedule::constant(1.7)];
        let n = 3000;
        for simd in Simd::available() {
            for (method, params, sched) in [
                (Method::Euler, &noisy, &flat),
                (Method::Heun, &noisy, &ramp),
                (Method::Rk4, &plain, &ramp),
            ] {
                let batch = Batch {
                    params,
                    schedules: sched,
                    init: init.view(),
                    ids: &ids,
                };
                // (split step, window start, ring capacity): window before
                // and after the split, rings that overflow (4) and not (200).
                for (split, w0, cap) in [
                    (1700, 900, 200),
                    (1700, 900, 4),
                    (1000, 2500, 64),
                    (1, 0, 8),
                ] {
                    let whole =
                        run_batch_from(&batch, &cfg(method, n, w0, cap, 0), &Start::BEGIN, simd)
                            .unwrap();
                    let first = run_batch_from(
                        &batch,
                        &cfg(method, split, w0.min(split), cap, 0),
                        &Start::BEGIN,
                        simd,
                    )
                    .unwrap();
                    let start = Start {
                        step: split,
                        origin: Origin::ZERO,
                        carry: Some(Carried {
                            rows: first.carry.view(),
                            touchdown: first.touchdown.view(),
                            liftoff: first.liftoff.view(),
                        }),
                    };
                    // Records on the same grid: from the first one at or after the split.
                    let rec0 = split.div_ceil(3) * 3;
                    let rest = run_batch_from(&batch, &cfg(method, n, w0, cap, rec0), &start, simd)
                        .unwrap();
                    let ctx = format!("{simd:?} {method:?} split {split} window {w0} cap {cap}");
                    if w0 < split {
                        same(&whole, &rest);
                    } else {
                        // The window began after the split: a fresh window,
                        // so the first part's statistics do not matter.
                        let fresh = Start {
                            carry: start.carry,
                            ..start
                        };
                        let again =
                            run_batch_from(&batch, &cfg(method, n, w0, cap, rec0), &fresh, simd)
                                .unwrap();
                        same(&whole, &again);
                    }
                    let j0 = (rec0 / 3) as usize;
                    assert_eq!(
                        bits(whole.records.slice(s![.., j0.., ..])),
                        bits(&rest.records),
                        "{ctx}"
                    );
                    assert_eq!(
                        bits(whole.record_time.slice(s![j0..])),
                        bits(&rest.record_time)
                    );
                }
            }
        }
    }

    #[test]
    fn a_carried_row_round_trips_and_bad_starts_are_refused() {
        let init = random_init(5, 3);
        let ids = [0, 1, 2];
        let batch = Batch {
            params: &[Params::horse()],
            schedules: &[Schedule::constant(1.5)],
            init: init.view(),
            ids: &ids,
        };
        let first = run_batch(&batch, &cfg(Method::Rk4, 500, 100, 16, 0)).unwrap();
        for row in first.carry.outer_iter() {
            let c = Carry::from_row(&row.to_vec()).unwrap();
            let mut back = vec![0.0; Carry::COLS];
            c.to_row(&mut back);
            assert_eq!(bits(&back), bits(row.iter()));
            assert_eq!(c.window_start, Some(100));
            assert_eq!(c.samples, 400);
        }
        let carried = Carried {
            rows: first.carry.view(),
            touchdown: first.touchdown.view(),
            liftoff: first.liftoff.view(),
        };
        let at = |step, carry| Start {
            step,
            origin: Origin::ZERO,
            carry,
        };
        let run = |c: RunConfig, s: Start| run_batch_from(&batch, &c, &s, Simd::detect());
        // The window must be the carried one, or begin at or after the split.
        assert!(run(cfg(Method::Rk4, 900, 200, 16, 500), at(500, Some(carried))).is_err());
        assert!(run(cfg(Method::Rk4, 900, 100, 16, 500), at(500, Some(carried))).is_ok());
        assert!(run(cfg(Method::Rk4, 900, 600, 16, 600), at(500, Some(carried))).is_ok());
        // Rings of another capacity: the newest events that fit go on.
        let bigger = run(cfg(Method::Rk4, 900, 100, 32, 500), at(500, Some(carried))).unwrap();
        let whole = run(cfg(Method::Rk4, 900, 100, 32, 0), Start::BEGIN).unwrap();
        if first.n_touchdown.iter().all(|&n| n <= 16) {
            assert_eq!(bits(&bigger.touchdown), bits(&whole.touchdown));
        }
        let fewer = run(cfg(Method::Rk4, 900, 100, 2, 500), at(500, Some(carried))).unwrap();
        let whole = run(cfg(Method::Rk4, 900, 100, 2, 0), Start::BEGIN).unwrap();
        assert_eq!(bits(&fewer.touchdown), bits(&whole.touchdown));
        assert_eq!(bits(&fewer.liftoff), bits(&whole.liftoff));
        // No carried state: a window that began earlier cannot go on.
        assert!(run(cfg(Method::Rk4, 900, 100, 16, 500), at(500, None)).is_err());
        // Records and the end from the first step on.
        assert!(run(cfg(Method::Rk4, 900, 600, 16, 400), at(500, Some(carried))).is_err());
        assert!(run(cfg(Method::Rk4, 500, 600, 16, 500), at(500, Some(carried))).is_err());
        // A row no run could leave.
        let mut bad = first.carry.clone();
        bad[[0, 0]] = 7.0; // a phase outside [0, 2π)
        let s = at(
            500,
            Some(Carried {
                rows: bad.view(),
                ..carried
            }),
        );
        assert!(run(cfg(Method::Rk4, 900, 600, 16, 600), s).is_err());
        // Another dt: the clock goes on from the split's time.
        let origin = Origin {
            step: 500,
            time: 500.0 * 0.02,
        };
        let c = RunConfig {
            dt: 0.01,
            ..cfg(Method::Rk4, 1500, 600, 16, 500)
        };
        let out = run_batch_from(
            &batch,
            &c,
            &Start {
                step: 500,
                origin,
                carry: Some(carried),
            },
            Simd::detect(),
        )
        .unwrap();
        assert_eq!(out.record_time[0], 10.0);
        assert_eq!(out.record_time[1], 10.0 + 3.0 * 0.01);
        assert!((out.window_t1[0] - 20.0).abs() < 1e-12);
        assert_eq!(out.window_t0[0], 11.0);
    }
}
