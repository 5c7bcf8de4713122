//! The engine against the plain scalar reference of `common/` (written from
//! the paper), on every instruction set this CPU has, for every method.

// Index loops over legs and modes read like the equations they implement.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{RefConfig, RefParams, RefRun, Rng, State};
use gaitmodes_core::engine::{run_batch_on, Batch, BatchOutput, Record, RunConfig, Simd, Stats};
use gaitmodes_core::integrate::{check_step, mode_step_limit, Method};
use gaitmodes_core::schedule::Schedule;
use gaitmodes_core::{Params, DIM};
use ndarray::{s, Array2};

/// 37 = two 16-lane blocks and five single lanes on AVX-512, four 8-lane
/// blocks and five single lanes on AVX2, nine 4-lane blocks and one on the
/// baseline: every kernel path, blocks and single lanes mixed.
const B: usize = 37;
const DT: f64 = 0.01;
const STEPS: u64 = 2000;
const WINDOW_START: u64 = 600;
/// Fewer than the window's events of every leg: the rings wrap.
const CAPACITY: usize = 2;
const RECORD: (u64, u64) = (1000, 7);

struct Case {
    params: Vec<RefParams>,
    knots: Vec<Vec<(f64, f64)>>,
    init: Vec<State>,
}

/// Lanes that differ in every parameter (σ = 0 in every third lane, so noisy
/// and deterministic lanes share blocks), in their ω(t) (ramps up, down and
/// through negative ω, and constants) and in their starts (phases far
/// outside [0, 2π), body modes away from rest).
fn case(noisy: bool, shared_schedule: bool, seed: u64) -> Case {
    let mut r = Rng(seed);
    let mut params = vec![];
    let mut knots = vec![];
    let mut init = vec![];
    let shared = vec![(0.0, 0.6), (8.0, 2.8), (14.0, 1.2)];
    for j in 0..B {
        let scale = |r: &mut Rng| r.uniform(0.6, 1.4);
        let mut n = common::PAPER_N;
        for row in n.iter_mut() {
            for v in row.iter_mut() {
                *v *= scale(&mut r);
            }
        }
        params.push(RefParams {
            g: r.uniform(0.2, 0.8),
            gamma: [
                r.uniform(1.5, 4.5),
                r.uniform(1.5, 4.5),
                r.uniform(1.5, 4.5),
            ],
            k: [
                r.uniform(3.0, 6.0),
                r.uniform(3.0, 6.0),
                r.uniform(8.0, 17.0),
            ],
            sigma: if noisy && j % 3 != 0 {
                r.uniform(0.02, 0.3)
            } else {
                0.0
            },
            n,
        });
        knots.push(if shared_schedule {
            shared.clone()
        } else {
            match j % 4 {
                0 => vec![(0.0, r.uniform(0.3, 3.0))],
                1 => vec![(2.0, r.uniform(0.3, 1.0)), (18.0, r.uniform(2.0, 3.5))],
                2 => vec![(0.0, 2.5), (5.0, -1.5), (12.0, r.uniform(0.5, 2.0))],
                _ => vec![(-1.0, 3.0), (7.5, 0.4), (9.0, 0.5), (30.0, 2.0)],
            }
        });
        let mut y = [0.0; DIM];
        for i in 0..4 {
            y[i] = r.uniform(-20.0, 40.0);
        }
        for v in y[4..].iter_mut() {
            *v = r.uniform(-0.3, 0.3);
        }
        init.push(y);
    }
    Case {
        params,
        knots,
        init,
    }
}

fn engine_run(c: &Case, method: Method, simd: Simd, seed: u64, w0: u64) -> BatchOutput {
    let params: Vec<Params> = c.params.iter().map(|p| p.to_engine()).collect();
    let scheds: Vec<Schedule> = c
        .knots
        .iter()
        .map(|k| {
            Schedule::new(
                k.iter().map(|p| p.0).collect(),
                k.iter().map(|p| p.1).collect(),
            )
        })
        .collect::<Result<_, _>>()
        .unwrap();
    let init = Array2::from_shape_fn((B, DIM), |(j, k)| c.init[j][k]);
    let ids: Vec<u64> = (0..B as u64).map(|j| 1000 + 3 * j).collect();
    let cfg = RunConfig {
        method,
        dt: DT,
        n_steps: STEPS,
        seed,
        record: Some(Record {
            start: RECORD.0,
            every: RECORD.1,
        }),
        stats: Some(Stats {
            start: w0,
            capacity: CAPACITY,
        }),
    };
    let one = scheds.windows(2).all(|w| w[0] == w[1]);
    let batch = Batch {
        params: &params,
        schedules: if one { &scheds[..1] } else { &scheds },
        init: init.view(),
        ids: &ids,
    };
    run_batch_on(&batch, &cfg, simd).unwrap()
}

fn reference_run(c: &Case, j: usize, method: &str, seed: u64, w0: u64) -> RefRun {
    let cfg = RefConfig {
        method,
        dt: DT,
        n_steps: STEPS,
        seed,
        window_start: w0,
        record: Some(RECORD),
    };
    common::run(
        &c.params[j],
        &c.knots[j],
        &c.init[j],
        1000 + 3 * j as u32,
        &cfg,
    )
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// Lane `j` of the engine's output against the reference, field by field.
fn assert_matches(out: &BatchOutput, j: usize, want: &RefRun, what: &str) {
    let tol = 1e-9;
    assert_eq!(out.status[j], 0, "{what} lane {j}: status");
    for k in 0..DIM {
        assert!(
            close(out.state[[j, k]], want.state[k], tol),
            "{what} lane {j}: state[{k}] {} vs {}",
            out.state[[j, k]],
            want.state[k]
        );
    }
    assert_eq!(
        out.records.shape()[1],
        want.records.len(),
        "{what}: records"
    );
    for (r, rec) in want.records.iter().enumerate() {
        for k in 0..DIM {
            assert!(
                close(out.records[[j, r, k]], rec[k], tol),
                "{what} lane {j}: record {r}[{k}]"
            );
        }
    }
    let expected_times = (0..want.records.len())
        .map(|r| (RECORD.0 + r as u64 * RECORD.1) as f64 * DT)
        .collect::<Vec<_>>();
    assert_eq!(
        out.record_time.to_vec(),
        expected_times,
        "{what}: record times"
    );
    for i in 0..4 {
        for (kind, ring, count, events) in [
            (
                "touchdown",
                &out.touchdown,
                &out.n_touchdown,
                &want.touchdown[i],
            ),
            ("liftoff", &out.liftoff, &out.n_liftoff, &want.liftoff[i]),
        ] {
            assert_eq!(
                count[[j, i]] as usize,
                events.len(),
                "{what} lane {j} leg {i}: {kind}s"
            );
            let kept = events.len().min(CAPACITY);
            let newest = &events[events.len() - kept..];
            let got = ring.slice(s![j, i, ..]);
            for (e, &t) in newest.iter().enumerate() {
                assert!(
                    (got[e] - t).abs() < 1e-9,
                    "{what} lane {j} leg {i}: {kind} {e}: {} vs {t}",
                    got[e]
                );
            }
            assert!(
                got.iter().skip(kept).all(|v| v.is_nan()),
                "{what}: NaN padding"
            );
        }
        assert!(
            (out.stance_time[[j, i]] - want.stance[i]).abs() < 1e-9,
            "{what} lane {j} leg {i}: stance {} vs {}",
            out.stance_time[[j, i]],
            want.stance[i]
        );
    }
    for x in 0..3 {
        assert!(
            close(out.mode_min[[j, x]], want.mode_min[x], tol),
            "{what} lane {j}: min"
        );
        assert!(
            close(out.mode_max[[j, x]], want.mode_max[x], tol),
            "{what} lane {j}: max"
        );
        assert!(
            close(out.mode_rms[[j, x]], want.mode_rms[x], tol),
            "{what} lane {j}: rms"
        );
    }
}

fn bits(a: &BatchOutput) -> Vec<u64> {
    let f = |x: &ndarray::ArrayD<f64>| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    [
        f(&a.state.clone().into_dyn()),
        f(&a.records.clone().into_dyn()),
        f(&a.touchdown.clone().into_dyn()),
        f(&a.liftoff.clone().into_dyn()),
        f(&a.stance_time.clone().into_dyn()),
        f(&a.mode_min.clone().into_dyn()),
        f(&a.mode_max.clone().into_dyn()),
        f(&a.mode_rms.clone().into_dyn()),
        a.n_touchdown
            .iter()
            .chain(a.n_liftoff.iter())
            .copied()
            .collect(),
    ]
    .concat()
}

fn check_method(method: Method, noisy: bool, w0: u64) {
    let levels = Simd::available();
    for shared in [true, false] {
        let seed = 7 + method as u64;
        let c = case(noisy, shared, seed);
        let want: Vec<RefRun> = (0..B)
            .map(|j| reference_run(&c, j, method.name(), seed, w0))
            .collect();
        let mut first: Option<Vec<u64>> = None;
        for &simd in &levels {
            let out = engine_run(&c, method, simd, seed, w0);
            let what = format!(
                "{} on {} (shared schedule: {shared})",
                method.name(),
                simd.name()
            );
            for j in 0..B {
                assert_matches(&out, j, &want[j], &what);
            }
            // Most rings wrap (the test covers their rotation); some legs
            // stop or run backwards (no events at all).
            let wrapped = out
                .n_touchdown
                .iter()
                .filter(|&&n| n as usize > CAPACITY)
                .count();
            let none = out.n_touchdown.iter().filter(|&&n| n == 0).count();
            assert!(wrapped >= B, "{what}: {wrapped} rings wrapped");
            assert!(shared || none > 0, "{what}: no leg ran backwards");
            let b = bits(&out);
            match &first {
                None => first = Some(b),
                Some(f) => assert!(f == &b, "{what}: bits differ from {}", levels[0].name()),
            }
        }
    }
}

#[test]
fn euler_matches_the_reference_on_every_instruction_set() {
    check_method(Method::Euler, true, WINDOW_START);
}

#[test]
fn heun_matches_the_reference_on_every_instruction_set() {
    check_method(Method::Heun, true, WINDOW_START);
}

#[test]
fn rk4_matches_the_reference_on_every_instruction_set() {
    check_method(Method::Rk4, false, WINDOW_START);
}

#[test]
fn a_window_from_the_first_step_matches_the_reference() {
    // Events from step 0 on: the half-cycle level of each initial phase
    // (some start in stance, some in swing, some cycles away from [0, 2π))
    // decides which crossing comes first.
    check_method(Method::Euler, true, 0);
}

#[test]
fn a_level_the_cpu_lacks_is_refused() {
    let c = case(false, true, 1);
    let params = [common::horse().to_engine()];
    let scheds = [Schedule::constant(1.5)];
    let init = Array2::from_shape_fn((B, DIM), |(j, k)| c.init[j][k]);
    let ids: Vec<u64> = (0..B as u64).collect();
    let batch = Batch {
        params: &params,
        schedules: &scheds,
        init: init.view(),
        ids: &ids,
    };
    let cfg = RunConfig {
        method: Method::Euler,
        dt: DT,
        n_steps: 10,
        seed: 0,
        record: None,
        stats: None,
    };
    for simd in Simd::ALL {
        let res = run_batch_on(&batch, &cfg, simd);
        assert_eq!(res.is_ok(), Simd::available().contains(&simd), "{simd:?}");
    }
    assert!(Simd::available().contains(&Simd::Generic));
    assert!(Simd::available().contains(&Simd::detect()));
}

#[test]
fn presets_are_the_papers() {
    // Through the outputs: each preset, run by the engine, against the
    // reference run with the paper's numbers; a changed constant moves the
    // states by far more than the tolerance.
    let start = {
        let mut y = [0.0; DIM];
        y[..4].copy_from_slice(&[0.3, 2.0, 4.1, 5.9]);
        y
    };
    for (engine, paper) in [
        (Params::horse(), common::horse()),
        (Params::camel(), common::camel()),
    ] {
        let init = Array2::from_shape_fn((1, DIM), |(_, k)| start[k]);
        let cfg = RunConfig {
            method: Method::Rk4,
            dt: DT,
            n_steps: 1500,
            seed: 0,
            record: None,
            stats: None,
        };
        let out = run_batch_on(
            &Batch {
                params: &[engine],
                schedules: &[Schedule::constant(1.5)],
                init: init.view(),
                ids: &[0],
            },
            &cfg,
            Simd::detect(),
        )
        .unwrap();
        let want = common::run(
            &paper,
            &[(0.0, 1.5)],
            &start,
            0,
            &RefConfig {
                method: "rk4",
                dt: DT,
                n_steps: 1500,
                seed: 0,
                window_start: 1500,
                record: None,
            },
        );
        for k in 0..DIM {
            assert!(close(out.state[[0, k]], want.state[k], 1e-10), "{k}");
        }
    }
}

#[test]
fn params_drift_is_the_papers_right_hand_side() {
    // `Params::drift` (the scalar model behind `integrate::step`) against the
    // paper's equations: presets and perturbed couplings, random states.
    let mut r = Rng(5);
    for p in [
        common::horse(),
        common::camel(),
        case(false, true, 3).params[4],
    ] {
        let engine = p.to_engine();
        for _ in 0..200 {
            let y: State = std::array::from_fn(|k| {
                if k < 4 {
                    r.uniform(-10.0, 10.0)
                } else {
                    r.uniform(-2.0, 2.0)
                }
            });
            let omega = r.uniform(-1.0, 4.0);
            let mut dy = [0.0; DIM];
            engine.drift(omega, &y, &mut dy);
            let want = common::drift(&p, omega, &y);
            for k in 0..DIM {
                assert!(
                    close(dy[k], want[k], 1e-14),
                    "{k}: {} vs {}",
                    dy[k],
                    want[k]
                );
            }
        }
    }
}

#[test]
fn the_coupling_signs_set_the_sign_of_each_modes_push() {
    // One leg in swing at the top of its arc (θ = π/2, sin θ = 1), the others
    // at θ = 0 (sin θ = 0), the body at rest: μ̈_X = n_iX exactly, so the sign
    // of each mode's acceleration is the sign of that leg's coupling (the
    // paper: n_0P < 0, n_1P > 0, ...). And with μ_X = 1 alone, a leg at θ = 0
    // (cos θ = 1) moves at ω − g + n_iX.
    let p = Params::horse();
    for i in 0..4 {
        let mut y = [0.0; DIM];
        y[i] = std::f64::consts::FRAC_PI_2;
        let mut dy = [0.0; DIM];
        p.drift(0.0, &y, &mut dy);
        for x in 0..3 {
            assert_eq!(dy[7 + x], common::PAPER_N[i][x], "leg {i} mode {x}");
        }
    }
    for x in 0..3 {
        let mut y = [0.0; DIM];
        y[4 + x] = 1.0;
        let mut dy = [0.0; DIM];
        p.drift(1.5, &y, &mut dy);
        for i in 0..4 {
            assert_eq!(dy[i], 1.5 - 0.5 + common::PAPER_N[i][x], "leg {i} mode {x}");
        }
        assert_eq!(dy[7 + x], -p.k[x], "restoring force of mode {x}");
    }
}

#[test]
fn the_step_limit_is_refused_at_and_above_the_limit() {
    // check_step refuses dt = limit exactly and accepts the largest double
    // below it, for every method, on the mode that sets the limit.
    let p = Params::horse();
    for method in [Method::Euler, Method::Heun, Method::Rk4] {
        let limit = (0..3)
            .map(|x| mode_step_limit(method, p.gamma[x], p.k[x]))
            .fold(f64::INFINITY, f64::min);
        let below = f64::from_bits(limit.to_bits() - 1);
        assert!(check_step(method, &p, limit).is_err(), "{}", method.name());
        assert!(check_step(method, &p, 2.0 * limit).is_err());
        assert!(check_step(method, &p, below).is_ok(), "{}", method.name());
    }
    // On the pitch mode (γ = 4, k = 16, λ = −2 ± i√12): Euler's |1 + λh| = 1
    // at h = γ/k = 1/4; Heun's |1 + z + z²/2| = 1 at z = λh = −1 ± i√3, h = 1/2.
    assert!((mode_step_limit(Method::Euler, 4.0, 16.0) - 0.25).abs() < 1e-9);
    assert!((mode_step_limit(Method::Heun, 4.0, 16.0) - 0.5).abs() < 1e-9);
}
