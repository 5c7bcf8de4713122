"""A straightforward NumPy implementation of the model, written from the paper.

It shares nothing with the package: its own presets and coupling matrix
(typed in from the paper's text, not read from ``gaitmodes``), its own
Philox4x32-10 and Box-Muller, integrators, phase wrapping and event
location, and, for the numbers the tests expect of each gait, the limit
cycles of the equations integrated with scipy's DOP853 and measured by its
own few lines. Tests compare the engine with it step by step and gait by
gait.

Parameters are plain dicts with the paper's names: ``g, gamma_P, gamma_T,
gamma_B, k_P, k_T, k_B`` and optionally ``sigma`` and ``n`` (a 4x3 coupling
matrix, rows LF, RF, LH, RH, columns P, T, B).
"""

from __future__ import annotations

import numpy as np

M0, M1 = np.uint64(0xD2511F53), np.uint64(0xCD9E8D57)
W0, W1 = 0x9E3779B9, 0xBB67AE85
MASK = np.uint64(0xFFFFFFFF)

# "let n_0P = n_2P = -1 and n_1P = n_3P = 1. Similarly, let n_0T = n_3T = -1
# and n_1T = n_2T = 1 and let n_0B = n_1B = -1, n_2B = n_3B = 1" (legs 0..3 =
# LF, RF, LH, RH).
N_P = np.array([-1.0, 1.0, -1.0, 1.0])
N_T = np.array([-1.0, 1.0, 1.0, -1.0])
N_B = np.array([-1.0, -1.0, 1.0, 1.0])
COUPLING = np.stack([N_P, N_T, N_B], axis=1)

# "In all of the numerical calculations, g = 0.5, gamma_B = 4.0, k_P = 3.9,
# k_T = 4.0 and k_B = 16.0"; (c)-(e) "gamma_P = 2.0 and gamma_T = 1.8",
# (f)-(h) "gamma_P = 1.8 and gamma_T = 2.0".
PRESETS = {
    "horse": {
        "g": 0.5,
        "gamma_P": 2.0,
        "gamma_T": 1.8,
        "gamma_B": 4.0,
        "k_P": 3.9,
        "k_T": 4.0,
        "k_B": 16.0,
    },
    "camel": {
        "g": 0.5,
        "gamma_P": 1.8,
        "gamma_T": 2.0,
        "gamma_B": 4.0,
        "k_P": 3.9,
        "k_T": 4.0,
        "k_B": 16.0,
    },
}


def params(preset: str, **overrides) -> dict:
    """A copy of a preset with fields changed."""
    return {**PRESETS[preset], **overrides}


def philox(ctr: list[int], key: list[int]) -> list[int]:
    c = [np.uint64(x) for x in ctr]
    k0, k1 = key
    for r in range(10):
        if r:
            k0 = (k0 + W0) & 0xFFFFFFFF
            k1 = (k1 + W1) & 0xFFFFFFFF
        p0 = M0 * c[0]
        p1 = M1 * c[2]
        hi0, lo0 = p0 >> np.uint64(32), p0 & MASK
        hi1, lo1 = p1 >> np.uint64(32), p1 & MASK
        c = [hi1 ^ c[1] ^ np.uint64(k0), lo1, hi0 ^ c[3] ^ np.uint64(k1), lo0]
    return [int(x) for x in c]


def _unit(word: int) -> float:
    # A 32-bit word as a uniform on the grid j / 2**32 in [0, 1).
    return word / 2.0**32


def normals(seed: int, traj: int, step: int) -> np.ndarray:
    # One Philox block per step; Box-Muller on (1 - U0, U1) and (1 - U2, U3).
    w = philox([step & 0xFFFFFFFF, step >> 32, traj, 0], [seed & 0xFFFFFFFF, seed >> 32])
    out = []
    for a, b in ((w[0], w[1]), (w[2], w[3])):
        u1 = 1.0 - _unit(a)
        u2 = _unit(b)
        r = np.sqrt(-2.0 * np.log(u1))
        out += [r * np.cos(2 * np.pi * u2), r * np.sin(2 * np.pi * u2)]
    return np.array(out)


def paper_drift(y: np.ndarray, omega: float, p: dict) -> np.ndarray:
    """The right-hand side with the paper's coupling, term by term as the paper prints it."""
    th0, th1, th2, th3, mu_p, mu_t, mu_b, v_p, v_t, v_b = y
    g = p["g"]
    c0, c1, c2, c3 = np.cos(th0), np.cos(th1), np.cos(th2), np.cos(th3)
    s0, s1, s2, s3 = np.sin(th0), np.sin(th1), np.sin(th2), np.sin(th3)
    return np.array(
        [
            omega + (-g - mu_p - mu_t - mu_b) * c0,
            omega + (-g + mu_p + mu_t - mu_b) * c1,
            omega + (-g - mu_p + mu_t + mu_b) * c2,
            omega + (-g + mu_p - mu_t + mu_b) * c3,
            v_p,
            v_t,
            v_b,
            -p["gamma_P"] * v_p - p["k_P"] * mu_p - s0 + s1 - s2 + s3,
            -p["gamma_T"] * v_t - p["k_T"] * mu_t - s0 + s1 + s2 - s3,
            -p["gamma_B"] * v_b - p["k_B"] * mu_b - s0 - s1 + s2 + s3,
        ]
    )


def drift(y: np.ndarray, omega: float, p: dict) -> np.ndarray:
    """The right-hand side for any coupling matrix ``p["n"]`` (the paper's by default)."""
    if "n" not in p:
        return paper_drift(y, omega, p)
    theta, mu, v = y[:4], y[4:7], y[7:10]
    n = np.asarray(p["n"], dtype=float)
    normal = -p["g"] + n @ mu
    dtheta = omega + normal * np.cos(theta)
    gamma = np.array([p["gamma_P"], p["gamma_T"], p["gamma_B"]])
    k = np.array([p["k_P"], p["k_T"], p["k_B"]])
    dv = -gamma * v - k * mu + n.T @ np.sin(theta)
    return np.concatenate([dtheta, v, dv])


def integrate(
    p: dict,
    omega,
    y0: np.ndarray,
    dt: float,
    n_steps: int,
    method: str = "euler",
    seed: int = 0,
    traj: int = 0,
):
    """States at every step (unwrapped phases) and events, as the model defines them."""
    w = omega if callable(omega) else (lambda t, c=omega: c)
    y = np.array(y0, dtype=float)
    cycles = np.floor(y[:4] / (2 * np.pi))
    y[:4] -= cycles * 2 * np.pi
    hmax = 2 * cycles + np.floor(y[:4] / np.pi)
    states = [np.concatenate([y[:4] + cycles * 2 * np.pi, y[4:]])]
    td: list[list[float]] = [[], [], [], []]
    lo: list[list[float]] = [[], [], [], []]
    sigma = p.get("sigma", 0.0)
    for n in range(n_steps):
        t = n * dt
        dw = np.zeros(10)
        if sigma:
            dw[:4] = sigma * np.sqrt(dt) * normals(seed, traj, n)
        old = y.copy()
        if method == "euler":
            y = y + dt * drift(y, w(t), p) + dw
        elif method == "heun":
            k1 = drift(y, w(t), p)
            k2 = drift(y + dt * k1 + dw, w(t + dt), p)
            y = y + 0.5 * dt * (k1 + k2) + dw
        elif method == "rk4":
            k1 = drift(y, w(t), p)
            k2 = drift(y + 0.5 * dt * k1, w(t + 0.5 * dt), p)
            k3 = drift(y + 0.5 * dt * k2, w(t + 0.5 * dt), p)
            k4 = drift(y + dt * k3, w(t + dt), p)
            y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[4:][np.abs(y[4:]) < 1e-250] = 0.0
        for i in range(4):
            h_new = 2 * cycles[i] + np.floor(y[i] / np.pi)
            while h_new > hmax[i]:
                hmax[i] += 1
                level = (hmax[i] - 2 * cycles[i]) * np.pi
                te = t + np.clip((level - old[i]) / (y[i] - old[i]), 0, 1) * dt
                (td if hmax[i] % 2 else lo)[i].append(te)
            m = np.floor(y[i] / (2 * np.pi))
            y[i] -= m * 2 * np.pi
            cycles[i] += m
        states.append(np.concatenate([y[:4] + cycles * 2 * np.pi, y[4:]]))
    return np.array(states), [np.array(x) for x in td], [np.array(x) for x in lo]


def measure(td: list[np.ndarray], lo: list[np.ndarray], strides: int) -> dict:
    """Stride period, duty factors and touchdown lags behind LF of a periodic
    gait, from ``strides`` strides of its events (LF's first touchdown starts)."""
    ref = td[0][: strides + 1]
    assert len(ref) == strides + 1, "too few LF touchdowns"
    period = float(np.diff(ref).mean())
    duty, lag = [], []
    for i in range(4):
        first = td[i][td[i] >= ref[0]][:strides]
        stance = [lo[i][lo[i] > t][0] - t for t in first]
        duty.append(float(np.mean(stance)) / period)
        lag.append(float((first[0] - ref[0]) / period) % 1.0)
    return {"stride_period": period, "duty_factor": np.array(duty), "phase_lag": np.array(lag)}


def orbit(p: dict, omega: float, y0: np.ndarray, strides: int = 4, rtol: float = 1e-10) -> dict:
    """The gait of the limit cycle through (or near) ``y0``, from the equations.

    Integrates ``strides`` strides with scipy's DOP853 (an adaptive 8th-order
    method, nothing like the engine's fixed steps) and locates touchdowns
    (θ mod 2π crossing π upwards: sin θ falling through 0) and lift-offs
    (crossing 2π: sin θ rising through 0) by its event root finder. Returns
    :func:`measure`'s numbers and ``periodicity``, the distance after one
    period between the state and its start (phases mod 2π), ~0 on a
    periodic orbit.
    """
    from scipy.integrate import solve_ivp

    def on(i: int, direction: float):
        def event(t, y):
            return np.sin(y[i])

        event.direction = direction
        return event

    # A generous time span for strides + 2 strides of LF.
    t_end = (strides + 2) * 2 * np.pi / max(omega - p["g"], 0.1) * 2
    events = [on(i, -1.0) for i in range(4)] + [on(i, 1.0) for i in range(4)]
    sol = solve_ivp(
        lambda t, y: drift(y, omega, p),
        (0.0, t_end),
        np.asarray(y0, dtype=float),
        method="DOP853",
        rtol=rtol,
        atol=rtol,
        events=events,
        dense_output=True,
    )
    td, lo = sol.t_events[:4], sol.t_events[4:]
    out = measure(td, lo, strides)
    a, b = sol.sol(td[0][0]), sol.sol(td[0][1])
    d = b - a
    d[:4] = (d[:4] + np.pi) % (2 * np.pi) - np.pi
    out["periodicity"] = float(np.abs(d).max())
    return out


def stepped_orbit(
    p: dict, omega: float, y0: np.ndarray, method: str, dt: float, strides: int = 4
) -> dict:
    """:func:`measure` of the gait that ``method`` at step ``dt`` settles on,
    from :func:`integrate` started at (or near) it: the orbit a fixed-step
    run approximates, O(dt^order) away from :func:`orbit`'s."""
    period = 2 * np.pi / max(omega - p["g"], 0.1)
    n_steps = int((strides + 2) * period * 2 / dt)
    _, td, lo = integrate(p, omega, y0, dt, n_steps, method)
    return measure(td, lo, strides)
