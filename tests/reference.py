"""A straightforward NumPy implementation of the model, written from MODEL.md.

It shares no code with the engine: its own Philox4x32-10, Box-Muller,
integrators, phase wrapping and event location. Tests compare the two step by
step.
"""

from __future__ import annotations

import numpy as np

M0, M1 = np.uint64(0xD2511F53), np.uint64(0xCD9E8D57)
W0, W1 = 0x9E3779B9, 0xBB67AE85
MASK = np.uint64(0xFFFFFFFF)

COUPLING = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [-1.0, 1.0, 1.0], [1.0, -1.0, 1.0]])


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


def drift(y: np.ndarray, omega: float, p: dict) -> np.ndarray:
    theta, mu, v = y[:4], y[4:7], y[7:10]
    n = np.asarray(p.get("n", COUPLING), dtype=float)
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
