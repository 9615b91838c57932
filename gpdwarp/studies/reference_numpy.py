"""The elastic GPD step written the way a user without Warp would: NumPy, vectorised over pairs.

Same equations as kernels/stress.py and kernels/forces.py (corrected gradient, Green-Lagrange
strain, Saint Venant-Kirchhoff stress, pairwise-antisymmetric forces, Ganzenmueller
hourglass control; no viscosity, no damage). It is the yardstick of `gpdwarp bench` and is
checked against the Warp kernels in tests/test_bench.py.
"""

from __future__ import annotations

import numpy as np


class NumpyElasticStep:
    def __init__(self, model, hourglass_alpha: float):
        off = model.neighbour_offsets.numpy()
        self.j = model.neighbour_indices.numpy()[: off[-1]].astype(np.int64)
        self.i = np.repeat(np.arange(model.particle_count), np.diff(off))
        self.g = model.pair_gradient.numpy()[: off[-1]].astype(np.float64)  # V_j grad_i W_ij
        self.X = model.reference_offsets_host.astype(np.float64)  # the kernels' coordinates
        self.V = float(model.dx**3)
        self.n = model.particle_count
        mat = model.material
        self.lam, self.mu, self.E = mat.lame_lambda, mat.shear_modulus, mat.youngs_modulus
        self.h = model.smoothing_length
        self.alpha = hourglass_alpha
        Xij = self.X[self.i] - self.X[self.j]
        M = self._sum_pairs(np.einsum("pa,pb->pab", -Xij, self.g))
        self.L = np.linalg.inv(0.5 * (M + np.transpose(M, (0, 2, 1))))
        R = np.linalg.norm(Xij, axis=1)
        q = R / self.h
        a = np.clip(1.0 - 0.5 * q, 0.0, None)
        W = 21.0 / (16.0 * np.pi * self.h**3) * a**4 * (2.0 * q + 1.0)
        self.Xij = Xij
        self.hg_weight = self.V * self.V * W / R**2

    def _sum_pairs(self, values: np.ndarray) -> np.ndarray:
        flat = values.reshape(len(values), -1)
        out = np.stack([np.bincount(self.i, weights=flat[:, c], minlength=self.n) for c in range(flat.shape[1])], axis=1)
        return out.reshape((self.n,) + values.shape[1:])

    def forces(self, u: np.ndarray) -> np.ndarray:
        """Internal + hourglass force [N] on each particle for displacement u [m]."""
        i, j = self.i, self.j
        H = self._sum_pairs(np.einsum("pa,pb->pab", u[j] - u[i], self.g))
        G = H @ self.L
        F = np.eye(3) + G
        Eg = 0.5 * (G + np.transpose(G, (0, 2, 1)) + np.transpose(G, (0, 2, 1)) @ G)
        tr = np.trace(Eg, axis1=1, axis2=2)
        S = self.lam * tr[:, None, None] * np.eye(3) + 2.0 * self.mu * Eg
        A = F @ S @ self.L
        f = self.V * self._sum_pairs(np.einsum("pab,pb->pa", A[i] + A[j], self.g))
        x = self.Xij + u[i] - u[j]
        r = np.linalg.norm(x, axis=1)
        e = x / r[:, None]
        delta = np.einsum("pa,pa->p", np.einsum("pab,pb->pa", F[i] + F[j], self.Xij) - 2.0 * x, e)
        f += self._sum_pairs((0.5 * self.alpha * self.E * self.hg_weight * delta)[:, None] * e)
        return f
