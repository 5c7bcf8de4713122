"""Near-minimax polynomial coefficients for the kernel's sin and cos.

On |r| <= pi/4, with z = r^2:

    sin r = r + r z S(z),          S of degree 5
    cos r = 1 - z/2 + z^2 C(z),    C of degree 5

S and C are fitted to the Taylor series of their targets (summed far beyond
double precision) by least squares on Chebyshev nodes with Lawson's
reweighting, which converges to the minimax fit of the absolute error of sin
and cos. Prints the coefficients as `crates/gaitmodes-core/src/vmath.rs`
uses them and the fit's worst absolute error. Run with numpy:

    python tools/fit_sincos.py
"""

from math import factorial, pi

import numpy as np

Z_MAX = (pi / 4) ** 2


def target_sin(z):
    """(sin r / r - 1) / z = sum_{k>=1} (-1)^k z^(k-1) / (2k+1)!."""
    s = np.zeros_like(z)
    for k in range(12, 0, -1):
        s = s * z + (-1) ** k / factorial(2 * k + 1)
    return s


def target_cos(z):
    """(cos r - 1 + z/2) / z^2 = sum_{k>=2} (-1)^k z^(k-2) / (2k)!."""
    s = np.zeros_like(z)
    for k in range(12, 1, -1):
        s = s * z + (-1) ** k / factorial(2 * k)
    return s


def fit(target, weight, degree=5, nodes=2000, rounds=30):
    """Coefficients (lowest degree first) and worst weighted error of the fit."""
    z = Z_MAX * (1 - np.cos(np.linspace(0, pi, nodes))) / 2
    lawson = np.ones(nodes)
    basis = np.vander(z, degree + 1, increasing=True)
    for _ in range(rounds):
        w = weight(z) * lawson
        coef, *_ = np.linalg.lstsq(basis * w[:, None], target(z) * w, rcond=None)
        err = np.abs((basis @ coef - target(z)) * weight(z))
        lawson = lawson * np.sqrt(err / err.max()) + 1e-3
    return coef, err.max()


def main():
    """Print the coefficient tables."""
    # The absolute error of sin is r^3 |S error|, that of cos z^2 |C error|.
    for name, target, weight in (
        ("SIN", target_sin, lambda z: z**1.5),
        ("COS", target_cos, lambda z: z**2),
    ):
        coef, err = fit(target, weight)
        print(f"// worst absolute error of the fit: {err:.2e}")
        print(f"const {name}: [f64; {len(coef)}] = [")
        for c in coef[::-1]:
            print(f"    {float(c)!r},")
        print("];")


if __name__ == "__main__":
    main()
