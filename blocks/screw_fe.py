"""Finite elements and exact discretisations of the ball-screw chain (blocks/screw_beam.py):
two-node rod elements (axial u and torsion th, consistent mass; docs/MODEL.md section 3),
their assembly, the bare rod with end conditions (for validation), and the exact
zero-order-hold and ramp responses of x' = A x + B u (scipy expm of augmented matrices,
remembered by content: crawlerfeed/linalg_cache.py)."""

from __future__ import annotations

import math

import numpy as np

from crawlerfeed.linalg_cache import expm  # scipy's, remembered by content (no scipy import)


def rod_element(l: float, EA: float, GJ: float, rhoA: float, rhoJ: float):
    """Two-node rod element, DOF [u1, th1, u2, th2] (docs/MODEL.md section 3): stiffness, consistent mass."""
    ka, kt = EA / l, GJ / l
    Ke = np.array([[ka, 0, -ka, 0], [0, kt, 0, -kt], [-ka, 0, ka, 0], [0, -kt, 0, kt]], float)
    ma, mt = rhoA * l / 6.0, rhoJ * l / 6.0
    Me = np.array([[2 * ma, 0, ma, 0], [0, 2 * mt, 0, mt], [ma, 0, 2 * ma, 0], [0, mt, 0, 2 * mt]], float)
    return Ke, Me


def rod_assemble(N: int, L: float, E: float, G: float, rho: float, d: float):
    """Global K, M of a free-free rod of N equal elements; DOF order [u0, th0, u1, th1, ...]."""
    A = math.pi * d * d / 4.0
    Jp = math.pi * d ** 4 / 32.0
    Ke, Me = rod_element(L / N, E * A, G * Jp, rho * A, rho * Jp)
    n = 2 * (N + 1)
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    for e in range(N):
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += Ke
        M[s, s] += Me
    return K, M


def rod_matrices(N: int, L: float, E: float, G: float, rho: float, d: float,
                 axial=("fixed", "free"), torsion=("fixed", "free")):
    """Bare rod with end conditions ('fixed' | 'free') per end for each motion.

    Returns (K, M, kept): the matrices with the fixed DOFs removed and the kept DOF indices.
    """
    K, M = rod_assemble(N, L, E, G, rho, d)
    fixed = []
    for bcs, off in ((axial, 0), (torsion, 1)):
        for end, node in zip(bcs, (0, N)):
            if end == "fixed":
                fixed.append(2 * node + off)
            elif end != "free":
                raise ValueError(f"end condition must be 'fixed' or 'free', got {end!r}")
    kept = [i for i in range(K.shape[0]) if i not in fixed]
    return K[np.ix_(kept, kept)], M[np.ix_(kept, kept)], kept


def ramp(A: np.ndarray, b: np.ndarray, h: float) -> np.ndarray:
    """Response x(h) = integral_0^h exp(A (h - tau)) b tau d tau to the input ramp u(tau) = tau
    (expm of [[A, b, 0], [0, 0, 1], [0, 0, 0]] h)."""
    n = A.shape[0]
    Z = np.zeros((n + 2, n + 2))
    Z[:n, :n], Z[:n, n], Z[n, n + 1] = A, b, 1.0
    return expm(Z * h)[:n, n + 1]


def zoh(A: np.ndarray, B: np.ndarray, h: float):
    """Exact zero-order-hold discretisation: x+ = Phi x + Gamma u (expm of the augmented matrix)."""
    n, m = B.shape
    Z = np.zeros((n + m, n + m))
    Z[:n, :n] = A
    Z[:n, n:] = B
    E = expm(Z * h)
    return E[:n, :n], E[:n, n:]
