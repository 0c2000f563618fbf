"""Modal form of a damped linear chain with one rigid-body mode, stepped exactly per mode.

The chain  M q'' + C q' + K q = Bf u  (first-order x = [q; q'], x' = A x + B u, y = Cy x) has

- one rigid-body mode phi (K phi = 0, C phi = 0; mass-normalised, phi^T M phi = 1). It is not
  diagonalisable: A has the Jordan chain A [phi; 0] = 0, A [0; phi] = [phi; 0]. Its coordinates
  r = phi^T M q, r' = phi^T M q' obey r'' = a.u, a = Bf^T phi, stepped exactly:
  r+ = r + h r' + h^2/2 a.u,  r'+ = r' + h a.u;
- elastic modes on the complement {l1 x = l2 x = 0} (l1 = [phi^T M, 0], l2 = [0, phi^T M]),
  which A leaves invariant. The damping C (modal on the bare screw, but the coupling c_c, the
  nut c_n and the screw's modal damping are not modal in the modes of the whole chain) is
  non-proportional, so the real undamped modes would couple through Phi^T C Phi; the complex
  modes of A diagonalise it exactly: A_e V = V Lambda, z = W x (W = V^-1 on the complement),
  z_k' = lambda_k z_k + beta_k.u, beta = W B. Each conjugate pair lambda = s +- i w is one real
  2x2 block [[s, w], [-w, s]], kept as one complex coordinate z_k (x gets 2 Re(v_k z_k)); its
  exact ZOH step is z+ = e^{lambda h} z + (e^{lambda h} - 1)/lambda beta.u.
- outputs y = Re(Cz z) + Cr [r; r'] (+ D_res u), Cz_k = s_k Cy v_k (s_k = 2 for a pair, 1 for a
  real, overdamped eigenvalue).

Truncation keeps the modes of lowest |lambda| (the undamped natural frequency at light damping).
For a dropped mode the quasi-static solution of z_k' = lambda_k z_k + beta_k.u is
z_k = -beta_k.u / lambda_k: the residual flexibility D_res = -Re(sum_dropped Cz_k beta_k /
lambda_k) (6 x 3), applied with the input held over the step (static correction; with all
modes dropped it is the chain's static elastic compliance -Cy A_e^-1 B on the complement).
"""

from __future__ import annotations

import math

import numpy as np

from crawlerfeed.linalg_cache import eig, eigh  # scipy's, remembered by content (no scipy import)


class ChainModes:
    """Rigid mode + complex elastic modes of (M, C, K, Bf, Cy), sorted by |lambda| (rad/s)."""

    def __init__(self, M, C, K, Bf, Cy, where: str = "chain"):
        n = M.shape[0]
        w2, Phi = eigh(K, M)                                    # Phi^T M Phi = I, Phi^T K Phi = w^2
        i0 = int(np.argmin(np.abs(w2)))
        phi, Pe = Phi[:, i0], np.delete(Phi, i0, axis=1)
        w = np.sqrt(np.delete(w2, i0))
        if not (w.min() > 1e-6 * w.max()) or np.abs(C @ phi).max() > 1e-8 * np.abs(C).max() * np.abs(phi).max():
            raise ValueError(f"{where}: the modal form needs exactly one rigid-body mode (K phi = C phi = 0)")
        # elastic part in the undamped chain modes eta = Pe^T M q, energy-scaled xi = [w eta; eta']:
        # xi' = Ae xi + Be u with Ae = [[0, w], [-w, -Pe^T C Pe]] (near normal: well-conditioned V)
        ne = w.size
        Ae = np.zeros((2 * ne, 2 * ne))
        Ae[:ne, ne:] = np.diag(w)
        Ae[ne:, :ne] = -np.diag(w)
        Ae[ne:, ne:] = -(Pe.T @ C @ Pe)
        Be = np.vstack([np.zeros((ne, Bf.shape[1])), Pe.T @ Bf])
        lam, V = eig(Ae)
        self.cond = float(np.linalg.cond(V))
        if not np.isfinite(self.cond) or self.cond > 1e8:
            raise ValueError(f"{where}: the elastic modes are (nearly) defective (condition {self.cond:.1e})")
        W = np.linalg.inv(V)
        keep = lam.imag >= 0.0                                   # one of each conjugate pair
        order = np.argsort(np.abs(lam[keep]), kind="stable")
        lam, V, W = lam[keep][order], V[:, keep][:, order], W[keep][order]
        s = np.where(lam.imag > 0.0, 2.0, 1.0)
        X = np.zeros((2 * n, 2 * ne))                            # x = X xi (elastic part)
        X[:n, :ne], X[n:, ne:] = Pe / w, Pe
        R = np.zeros((2 * n, 2))                                 # x = R [r; r'] (rigid part)
        R[:n, 0], R[n:, 1] = phi, phi
        self.lam = lam                                           # 1/s
        self.beta = W @ Be                                       # (K, m)
        self.Cz = (Cy @ X @ V) * s                               # (p, K)
        self.a = phi @ Bf                                        # rigid acceleration per input
        self.Cr = Cy @ R                                         # (p, 2): outputs per [r, r']

    @property
    def frequencies(self) -> np.ndarray:
        """Natural frequency |lambda| / 2 pi of each elastic mode (Hz)."""
        return np.abs(self.lam) / (2.0 * math.pi)

    def kept(self, modes: int = 0, cutoff: float = 0.0) -> int:
        """How many modes a truncation keeps: the first `modes` if > 0, else those up to `cutoff`
        Hz (0: all)."""
        if modes > 0:
            return min(int(modes), len(self.lam))
        if cutoff > 0.0:
            return int(np.searchsorted(self.frequencies, cutoff, side="right"))
        return len(self.lam)

    def residual(self, k: int) -> np.ndarray:
        """D_res (p x m): quasi-static output of the modes k, k+1, ... for a held input."""
        d = self.Cz[:, k:] @ (self.beta[k:] / self.lam[k:, None])
        return -d.real

    def truncate(self, k: int) -> "Truncated":
        """The first k modes, the rigid pair and the static correction of the others."""
        return Truncated(self.lam[:k].copy(), np.ascontiguousarray(self.beta[:k]), self.Cz[:, :k], self.Cr,
                         self.residual(k), self.a)


class Truncated:
    """k kept modes on the real state xi = [Re z_1, Im z_1, ..., Re z_k, Im z_k, r, r']:
    y = Cm xi + D u (D: static correction of the dropped modes)."""

    def __init__(self, lam, beta, Cz, Cr, D, a):
        k = lam.size
        self.k, self.lam, self.beta, self.D, self.a = k, lam, beta, D, a
        self.Cm = np.zeros((Cz.shape[0], 2 * k + 2))
        self.Cm[:, 0:2 * k:2], self.Cm[:, 1:2 * k:2], self.Cm[:, 2 * k:] = Cz.real, -Cz.imag, Cr

    def tables(self, h: float):
        """(Phi, Gamma, e^{lambda h}, G) of xi for the step h: a 2x2 block e^{s h} [[cos w h,
        -sin w h], [sin w h, cos w h]] per mode, [[1, h], [0, 1]] for the rigid pair; Gamma:
        [Re, Im] of G = (e^{lambda h} - 1)/lambda beta per mode and [h^2/2 a; h a]."""
        k = self.k
        ez, g = step_factors(self.lam, h)
        G = g[:, None] * self.beta
        Phi = np.zeros((2 * k + 2, 2 * k + 2))
        i = np.arange(0, 2 * k, 2)
        Phi[i, i], Phi[i, i + 1], Phi[i + 1, i], Phi[i + 1, i + 1] = ez.real, -ez.imag, ez.imag, ez.real
        Phi[2 * k:, 2 * k:] = [[1.0, h], [0.0, 1.0]]
        Gam = np.zeros((2 * k + 2, self.beta.shape[1]))
        Gam[i], Gam[i + 1], Gam[2 * k], Gam[2 * k + 1] = G.real, G.imag, 0.5 * h * h * self.a, h * self.a
        return Phi, Gam, ez, np.ascontiguousarray(G)

    def rigid_and_outputs(self, Phi, Gam):
        """S with [r+, r'+, y(t+h)] = S [Re z+, Im z+, r, r', u] (z+ stepped before): O(k) rows."""
        k, m, p = 2 * self.k, Gam.shape[1], self.Cm.shape[0]
        R = np.hstack([Phi[k:, k:], Gam[k:]])                # [r+, r'+] per [r, r', u]
        S = np.zeros((2 + p, k + 2 + m))
        S[:2, k:] = R
        S[2:, :k], S[2:, k:] = self.Cm[:, :k], self.Cm[:, k:] @ R
        S[2:, k + 2:] += self.D
        return S


def step_factors(lam: np.ndarray, h: float):
    """(e^{lambda h}, (e^{lambda h} - 1)/lambda) per mode, without cancellation at small |lambda h|:
    e^{a+ib} - 1 = expm1(a) cos b - 2 sin^2(b/2) + i e^a sin b (as the C model computes it)."""
    a, b = lam.real * h, lam.imag * h
    ea = np.exp(a)
    ez = ea * np.cos(b) + 1j * (ea * np.sin(b))
    em1 = (np.expm1(a) * np.cos(b) - 2.0 * np.sin(0.5 * b) ** 2) + 1j * (ea * np.sin(b))
    return ez, em1 / lam
