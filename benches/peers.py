"""The implementations a competent user would write instead of gaitmodes.

Each peer integrates the model of docs/model.md with Euler–Maruyama for a
batch of initial states and returns the final states; ``history`` returns the
unwrapped phases of one deterministic run over its last steps, so that the
harness can check the peer's gait and duty factor against the engine before
timing it. Peers that need a package that is not installed are reported as
unavailable, not faked.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

import gaitmodes as gm

P = gm.Params.preset("horse")
N = P.coupling  # (4, 3)
G = P.g
GAMMA = P.gamma
K = P.k
OMEGA = 1.5


# --------------------------------------------------------------------------- engine


def engine_run(y0: np.ndarray, n_steps: int, dt: float, sigma: float, seed: int) -> np.ndarray:
    ens = gm.ensemble(
        P.replace(sigma=sigma),
        OMEGA,
        n=len(y0),
        t_end=n_steps * dt,
        dt=dt,
        seed=seed,
        init=y0,
        window=n_steps * dt,
        capacity=64,
    )
    return ens.raw["state"]


def engine_history(y0: np.ndarray, n_steps: int, dt: float, last: int) -> np.ndarray:
    sim = gm.simulate(P, OMEGA, t_end=n_steps * dt, dt=dt, init=y0[0], record=last * dt)
    return sim.theta_unwrapped


# --------------------------------------------------------------------------- NumPy


def numpy_run(
    y0: np.ndarray, n_steps: int, dt: float, sigma: float, seed: int, last: int = 0
) -> np.ndarray:
    """Vectorised over the batch; one Python iteration per step."""
    rng = np.random.default_rng(seed)
    th, mu, v = y0[:, :4].copy(), y0[:, 4:7].copy(), y0[:, 7:10].copy()
    amp = sigma * math.sqrt(dt)
    hist = []
    for step in range(n_steps):
        s, c = np.sin(th), np.cos(th)
        normal = -G + mu @ N.T
        dth = OMEGA + normal * c
        dv = -GAMMA * v - K * mu + s @ N
        th = th + dt * dth
        mu, v = mu + dt * v, v + dt * dv
        if sigma:
            th += amp * rng.standard_normal(th.shape)
        if last and step >= n_steps - last:
            hist.append(th[0].copy())
    if last:
        return np.array(hist)
    return np.concatenate([th, mu, v], axis=1)


def numpy_history(y0: np.ndarray, n_steps: int, dt: float, last: int) -> np.ndarray:
    return numpy_run(y0, n_steps, dt, 0.0, 0, last=last)


# --------------------------------------------------------------------------- Numba


def _numba_kernels() -> tuple[Callable, Callable]:
    import numba

    @numba.njit(inline="always")
    def step(y, dt, amp, noisy, n, g, gamma, k, omega):
        # One Euler-Maruyama step in place, scalar locals only (no allocation).
        s0, s1, s2, s3 = np.sin(y[0]), np.sin(y[1]), np.sin(y[2]), np.sin(y[3])
        c0, c1, c2, c3 = np.cos(y[0]), np.cos(y[1]), np.cos(y[2]), np.cos(y[3])
        m0, m1, m2 = y[4], y[5], y[6]
        v0, v1, v2 = y[7], y[8], y[9]
        d0 = omega + (-g + n[0, 0] * m0 + n[0, 1] * m1 + n[0, 2] * m2) * c0
        d1 = omega + (-g + n[1, 0] * m0 + n[1, 1] * m1 + n[1, 2] * m2) * c1
        d2 = omega + (-g + n[2, 0] * m0 + n[2, 1] * m1 + n[2, 2] * m2) * c2
        d3 = omega + (-g + n[3, 0] * m0 + n[3, 1] * m1 + n[3, 2] * m2) * c3
        f0 = n[0, 0] * s0 + n[1, 0] * s1 + n[2, 0] * s2 + n[3, 0] * s3
        f1 = n[0, 1] * s0 + n[1, 1] * s1 + n[2, 1] * s2 + n[3, 1] * s3
        f2 = n[0, 2] * s0 + n[1, 2] * s1 + n[2, 2] * s2 + n[3, 2] * s3
        y[0] += dt * d0
        y[1] += dt * d1
        y[2] += dt * d2
        y[3] += dt * d3
        y[4] = m0 + dt * v0
        y[5] = m1 + dt * v1
        y[6] = m2 + dt * v2
        y[7] = v0 + dt * (-gamma[0] * v0 - k[0] * m0 + f0)
        y[8] = v1 + dt * (-gamma[1] * v1 - k[1] * m1 + f1)
        y[9] = v2 + dt * (-gamma[2] * v2 - k[2] * m2 + f2)
        if noisy:
            for i in range(4):
                y[i] += amp * np.random.standard_normal()

    @numba.njit(parallel=True, fastmath=False, cache=False)
    def run(y0, n_steps, dt, sigma, seed, n, g, gamma, k, omega):
        np.random.seed(seed)
        b = y0.shape[0]
        out = np.empty_like(y0)
        amp = sigma * np.sqrt(dt)
        for j in numba.prange(b):
            y = y0[j].copy()
            for _ in range(n_steps):
                step(y, dt, amp, sigma > 0.0, n, g, gamma, k, omega)
            out[j] = y
        return out

    @numba.njit(cache=False)
    def history(y0, n_steps, dt, last, n, g, gamma, k, omega):
        y = y0.copy()
        hist = np.empty((last, 4))
        dy = np.empty(10)
        for step in range(n_steps):
            for i in range(4):
                normal = -g + n[i, 0] * y[4] + n[i, 1] * y[5] + n[i, 2] * y[6]
                dy[i] = omega + normal * np.cos(y[i])
            for x in range(3):
                force = 0.0
                for i in range(4):
                    force += n[i, x] * np.sin(y[i])
                dy[4 + x] = y[7 + x]
                dy[7 + x] = -gamma[x] * y[7 + x] - k[x] * y[4 + x] + force
            for m in range(10):
                y[m] += dt * dy[m]
            if step >= n_steps - last:
                hist[step - (n_steps - last)] = y[:4]
        return hist

    return run, history


_NUMBA: tuple[Callable, Callable] | None = None


def numba_run(y0: np.ndarray, n_steps: int, dt: float, sigma: float, seed: int) -> np.ndarray:
    global _NUMBA
    _NUMBA = _NUMBA or _numba_kernels()
    return _NUMBA[0](y0, n_steps, dt, sigma, seed, N, G, GAMMA, K, OMEGA)


def numba_history(y0: np.ndarray, n_steps: int, dt: float, last: int) -> np.ndarray:
    global _NUMBA
    _NUMBA = _NUMBA or _numba_kernels()
    return _NUMBA[1](y0[0], n_steps, dt, last, N, G, GAMMA, K, OMEGA)


# --------------------------------------------------------------------------- JAX


def _jax_drift():
    import jax.numpy as jnp

    n, gamma, k = jnp.asarray(N), jnp.asarray(GAMMA), jnp.asarray(K)

    def drift(y):
        th, mu, v = y[:4], y[4:7], y[7:10]
        normal = -G + n @ mu
        return jnp.concatenate(
            [OMEGA + normal * jnp.cos(th), v, -gamma * v - k * mu + n.T @ jnp.sin(th)]
        )

    return drift


_JAX: dict = {}


def jax_run(y0: np.ndarray, n_steps: int, dt: float, sigma: float, seed: int) -> np.ndarray:
    """jit + vmap over the batch + lax.scan over the steps."""
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    key = (n_steps, dt, sigma, y0.shape)
    if key not in _JAX:
        drift = _jax_drift()
        amp = sigma * math.sqrt(dt)

        def one(y, rng):
            def step(y, k):
                y = y + dt * drift(y)
                if sigma:
                    y = y.at[:4].add(amp * jax.random.normal(k, (4,), dtype=jnp.float64))
                return y, None

            y, _ = jax.lax.scan(step, y, jax.random.split(rng, n_steps))
            return y

        _JAX[key] = jax.jit(jax.vmap(one))
    rngs = jax.random.split(jax.random.PRNGKey(seed), len(y0))
    return np.asarray(_JAX[key](jnp.asarray(y0), rngs).block_until_ready())


def jax_history(y0: np.ndarray, n_steps: int, dt: float, last: int) -> np.ndarray:
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    drift = _jax_drift()

    def step(y, _):
        y = y + dt * drift(y)
        return y, y[:4]

    _, th = jax.jit(lambda y: jax.lax.scan(step, y, None, length=n_steps))(jnp.asarray(y0[0]))
    return np.asarray(th)[-last:]


# --------------------------------------------------------------------------- Diffrax

_DFX: dict = {}


def diffrax_run(y0: np.ndarray, n_steps: int, dt: float, sigma: float, seed: int) -> np.ndarray:
    """diffeqsolve with the Euler solver, vmapped over the batch."""
    import diffrax
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    key = (n_steps, dt, sigma, y0.shape)
    if key not in _DFX:
        drift = _jax_drift()
        t1 = n_steps * dt
        diff = jnp.zeros((10, 4)).at[:4, :4].set(sigma * jnp.eye(4))

        def one(y, rng):
            ode = diffrax.ODETerm(lambda t, y, a: drift(y))
            if sigma:
                bm = diffrax.UnsafeBrownianPath(shape=(4,), key=rng)
                terms = diffrax.MultiTerm(ode, diffrax.ControlTerm(lambda t, y, a: diff, bm))
            else:
                terms = ode
            sol = diffrax.diffeqsolve(
                terms,
                diffrax.Euler(),
                t0=0.0,
                t1=t1,
                dt0=dt,
                y0=y,
                saveat=diffrax.SaveAt(t1=True),
                max_steps=n_steps + 8,
                adjoint=diffrax.DirectAdjoint() if sigma else diffrax.RecursiveCheckpointAdjoint(),
            )
            return sol.ys[-1]

        _DFX[key] = jax.jit(jax.vmap(one))
    rngs = jax.random.split(jax.random.PRNGKey(seed), len(y0))
    return np.asarray(_DFX[key](jnp.asarray(y0), rngs).block_until_ready())


def diffrax_history(y0: np.ndarray, n_steps: int, dt: float, last: int) -> np.ndarray:
    import diffrax
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    drift = _jax_drift()
    ts = jnp.arange(n_steps - last + 1, n_steps + 1) * dt
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, a: drift(y)),
        diffrax.Euler(),
        t0=0.0,
        t1=n_steps * dt,
        dt0=dt,
        y0=jnp.asarray(y0[0]),
        saveat=diffrax.SaveAt(ts=ts),
        max_steps=n_steps + 8,
    )
    return np.asarray(sol.ys)[:, :4]


PEERS: dict[str, tuple[Callable, Callable, str | None]] = {
    "gaitmodes": (engine_run, engine_history, None),
    "numpy": (numpy_run, numpy_history, None),
    "numba": (numba_run, numba_history, "numba"),
    "jax": (jax_run, jax_history, "jax"),
    "diffrax": (diffrax_run, diffrax_history, "diffrax"),
}
"""name -> (run, history, module it needs)."""


def available(name: str) -> bool:
    mod = PEERS[name][2]
    if mod is None:
        return True
    import importlib.util

    return importlib.util.find_spec(mod) is not None
