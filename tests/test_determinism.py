"""Counter-based noise: bit-identical results whatever the threads or the batch split."""

import os
import subprocess
import sys

import numpy as np
import pytest

import gaitmodes as gm

# 37 = two 16-lane blocks and five single lanes on AVX-512 (four 8-lane blocks
# and five on AVX2): every kernel path, and trajectories that change path
# between the splits below.
KW = dict(n=37, t_end=300.0, window=100.0, seed=7, sigma=0.05, record="window", record_every=50)


def fields(ens):
    r = ens.raw
    return {
        k: r[k]
        for k in (
            "state",
            "records",
            "touchdown",
            "liftoff",
            "n_touchdown",
            "stance_time",
            "mode_rms",
        )
    }


def assert_identical(a, b):
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_thread_count_does_not_change_bits():
    one = fields(gm.ensemble("horse", 1.5, threads=1, **KW))
    two = fields(gm.ensemble("horse", 1.5, threads=2, **KW))
    three = fields(gm.ensemble("horse", 1.5, threads=3, **KW))
    assert_identical(one, two)
    assert_identical(one, three)


def test_batch_split_does_not_change_bits():
    whole = gm.ensemble("horse", 1.5, **KW)
    kw = {**KW, "n": 5}
    head = gm.ensemble("horse", 1.5, first_id=0, **kw)
    tail = gm.ensemble("horse", 1.5, first_id=5, **{**KW, "n": 32})
    for k, v in fields(whole).items():
        np.testing.assert_array_equal(
            v, np.concatenate([fields(head)[k], fields(tail)[k]]), err_msg=k
        )
    chunked = gm.ensemble("horse", 1.5, chunk=20, **KW)
    assert_identical(fields(whole), fields(chunked))


def test_single_run_equals_its_ensemble_member():
    ens = gm.ensemble("camel", 1.5, **KW)
    sim = gm.simulate(
        "camel",
        1.5,
        t_end=300.0,
        window=100.0,
        seed=7,
        sigma=0.05,
        trajectory_id=9,
        record="window",
        record_every=50,
    )
    np.testing.assert_array_equal(sim.final_state, ens.raw["state"][9])


def test_seed_and_id_change_the_noise():
    a = gm.ensemble("horse", 1.5, **KW).raw["state"]
    b = gm.ensemble("horse", 1.5, **{**KW, "seed": 8}).raw["state"]
    assert not np.array_equal(a, b)
    assert len({tuple(r) for r in a}) == len(a)


SIMD_SCRIPT = """
import sys, numpy as np, gaitmodes as gm
method = sys.argv[2]
sigma = 0.0 if method == "rk4" else 0.05
e = gm.ensemble("horse", 1.5, n=37, t_end=200.0, window=100.0, seed=3, sigma=sigma, method=method)
np.save(sys.argv[1], np.concatenate([e.raw["state"].ravel(), e.raw["touchdown"].ravel()]))
print(gm._engine.simd_level())
"""


def run_on(level, method, tmp_path):
    path = tmp_path / f"{level}-{method}.npy"
    env = {**os.environ, "GAITMODES_SIMD": level}
    out = subprocess.run(
        [sys.executable, "-c", SIMD_SCRIPT, str(path), method],
        check=True,
        env=env,
        capture_output=True,
        text=True,
    )
    return out.stdout.strip(), np.load(path).view(np.uint64)


@pytest.mark.subprocess
@pytest.mark.parametrize("level", ["avx2", "avx512"])
@pytest.mark.parametrize("method", ["euler", "heun", "rk4"])
def test_instruction_sets_give_the_same_bits(tmp_path, level, method):
    # The kernel is compiled for AVX-512, AVX2 and baseline x86-64 with
    # different block widths (16, 8, 4 lanes; 37 runs mix blocks and single
    # lanes); each lane's arithmetic is the same. A level this CPU lacks
    # would silently run another one, so the test asks which level ran.
    if level not in gm._engine.simd_levels():
        pytest.skip(f"this CPU has no {level} (it has {gm._engine.simd_levels()})")
    ran, bits = run_on(level, method, tmp_path)
    assert ran == level
    ran, baseline = run_on("generic", method, tmp_path)
    assert ran == "generic"
    np.testing.assert_array_equal(bits, baseline)


def test_the_best_level_runs_by_default():
    levels = gm._engine.simd_levels()
    assert levels[0] == "generic" and set(levels) <= {"generic", "avx2", "avx512"}
    if "GAITMODES_SIMD" not in os.environ:
        assert gm._engine.simd_level() == levels[-1]


@pytest.mark.parametrize("chunk", [None, 7, 64])
def test_a_streamed_ensemble_summary_is_the_full_ones(chunk):
    # keep="summary" streams the batch in chunks and keeps 41 bytes a
    # trajectory: the same labels and the same summary as the full ensemble.
    kw = dict(n=150, t_end=300.0, window=100.0, sigma=0.02, seed=5)
    full = gm.ensemble("horse", [0.7, 1.5, 3.0] * 50, **kw)
    tally = gm.ensemble("horse", [0.7, 1.5, 3.0] * 50, keep="summary", chunk=chunk, **kw)
    assert isinstance(tally, gm.result.Tally)
    assert list(tally.labels) == list(full.labels)
    assert tally.summary() == full.summary()
    assert tally.run_info() == full.run_info()
    assert tally.codes.nbytes + tally.duty_factor.nbytes + tally.stride_period.nbytes == 150 * 41
    with pytest.raises(gm.ConfigError, match="keep = 'events': allowed 'all' or 'summary'"):
        gm.ensemble("horse", 1.5, n=2, t_end=10.0, keep="events")
