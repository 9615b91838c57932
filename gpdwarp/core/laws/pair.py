"""The pair law (`damage_law = pair`): crack facets cut pairs, and cut pairs soften with a fracture energy.

A failure gives the particle a crack facet instead of a release; every pair whose reference
segment crosses it is cut and softens on its facet (its normal and tangential weights fall as the
crack spends G_I or G_II), closed cracks carry their compression (kernels/pairs.py has the law,
kernels/facets.py the facet geometry). No particle leaves the sums; the correction matrices stay
those of the intact configuration; the force kernel resolves cut pairs through their weights.
Option `crack_tracking`: failures near a crack only continue it in its plane.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from gpdwarp.core.laws.base import DamageLaw, pair_ends, register_law
from gpdwarp.kernels import pairs as pair_kernels

# the benchmarked state: this share of the particles has a crack facet (normal along x, the
# lateral direction of the prism) and its pairs are cut, half-way softened, so that the kernels
# run their cut-pair branches on about 30% of the pairs (the state near the peak)
BENCH_FACET_FRACTION = 0.1


@register_law
class PairLaw(DamageLaw):
    name = "pair"
    description = "a failure's crack facet cuts the pairs across it, which soften with G_I or G_II (kernels/pairs.py)"
    options = {"crack_tracking": False}
    weighted_pairs = True
    uses_pair_twin = True
    damage_title = "broken fraction of pairs"
    damage_continuous = True

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        self.crack_tracking = bool(self.crack_tracking)
        model = solver.model
        n, d, m = model.particle_count, model.device, max(model.pair_count, 1)
        self._pairs = model.pair_count
        # V psi before this step's weight changes (kernels/pairs.py compute_energy_before_pairs); -1: none
        self.particle_energy_before_reform = wp.full(n, -1.0, dtype=float, device=d)
        # the law's history, one entry per listed pair, both ends alike. Weights are double-buffered:
        # the energy a change frees is evaluated with the old ones (step)
        self.pair_weight = wp.full(m, wp.vec2(1.0, 1.0), dtype=wp.vec2, device=d)
        self.pair_weight_next = wp.full(m, wp.vec2(1.0, 1.0), dtype=wp.vec2, device=d)
        self.pair_facet = wp.full(m, pair_kernels.NO_FACET, dtype=wp.int32, device=d)
        self.pair_softening = wp.zeros(m, dtype=float, device=d)
        self.pair_break_time = wp.full(m, -1.0, dtype=float, device=d)
        self.particle_facet_normal = wp.zeros(n, dtype=wp.vec3, device=d)
        self.particle_facet_strength = wp.zeros(n, dtype=wp.vec3, device=d)
        self.particle_facet_flag = wp.zeros(n, dtype=wp.int32, device=d)
        # the solver's dirty flags mark the particles whose weights changed (the correction stays the
        # intact one, formed at the first step)
        solver.particle_dirty.zero_()
        model.pair_twin  # noqa: B018  (built now, not inside the first step)

    def step(self, solver, state_in, state_out, time, dt):
        m = solver.model
        solver.ensure_correction()
        # weights at the new displacement, then the energy the change frees at that displacement
        pair_kernels.launch_update_pair_softening(m, solver, self, state_in, state_out, time)
        pair_kernels.launch_energy_before_pairs(m, solver, self, state_out)
        self.pair_weight, self.pair_weight_next = self.pair_weight_next, self.pair_weight
        pair_kernels.launch_stress_pairs(m, solver, self, state_in, state_out, time)
        pair_kernels.launch_assign_facet_pairs(m, solver, self, state_out, time)

    def stress(self, solver, before, state):
        self.particle_energy_before_reform.fill_(-1.0)
        solver.ensure_correction()
        pair_kernels.launch_stress_pairs(solver.model, solver, self, before, state, state.time)
        pair_kernels.launch_assign_facet_pairs(solver.model, solver, self, state, state.time)

    def pair_weights(self):
        return self.pair_weight, self.pair_facet, self.particle_facet_normal

    def output_arrays(self):
        p = self._pairs
        return {"pair_softening": self.pair_softening.numpy()[:p], "pair_facet": self.pair_facet.numpy()[:p],
                "pair_break_time": self.pair_break_time.numpy()[:p],
                "particle_facet_normal": self.particle_facet_normal.numpy()}

    # ---------------------------------------------------------------- hand-made states

    def break_pairs(self, pairs: np.ndarray, facet: int, normal=(0.0, 0.0, 0.0)) -> None:
        """The listed pair entries (give both ends) broken by hand, as cut by `facet`'s facet with
        `normal` (zero: no direction in which the crack closes, a cavity)."""
        for name in ("pair_weight", "pair_weight_next"):
            getattr(self, name).numpy()[pairs] = 0.0
        self.pair_facet.numpy()[pairs] = facet
        self.pair_softening.numpy()[pairs] = 1.0
        self.particle_facet_normal.numpy()[facet] = np.asarray(normal, np.float32)
        self.particle_facet_strength.numpy()[facet] = (1.0, 1.0, 0.0)

    def open_pore(self, solver, state, particle):
        """All the particle's pairs broken, no closure direction: a cavity."""
        state.particle_damage.numpy()[particle] = 1
        state.particle_damage_time.numpy()[particle] = 0.0
        off = solver.model.neighbour_offsets.numpy()
        own = np.arange(off[particle], off[particle + 1])
        self.break_pairs(np.concatenate([own, solver.model.pair_twin.numpy()[own]]), particle)

    def prepare_benchmark(self, solver, state):
        """Facets on every k-th particle (BENCH_FACET_FRACTION) and their pairs cut at weights (0.5, 1)."""
        model = solver.model
        n = model.particle_count
        facet = np.arange(0, n, int(round(1.0 / BENCH_FACET_FRACTION)))
        damage = np.zeros(n, np.int32)
        damage[facet] = 1
        state.particle_damage.assign(damage)
        state.particle_damage_time.assign(np.where(damage != 0, 0.0, -1.0).astype(np.float32))
        normals = np.zeros((n, 3), np.float32)
        normals[facet, 0] = 1.0
        self.particle_facet_normal.assign(normals)
        strengths = np.zeros((n, 3), np.float32)
        strengths[facet] = (model.material.uniaxial_tensile_strength, model.material.cohesion_ratio * model.material.sigma_c,
                            1.0)
        self.particle_facet_strength.assign(strengths)
        owner, idx = pair_ends(model)
        p = np.where(damage[owner] != 0, owner, idx)  # the facet particle of each pair that has one
        cut = (damage[owner] != 0) | (damage[idx] != 0)
        pair_facet = self.pair_facet.numpy()
        pair_facet[: model.pair_count][cut] = p[cut]
        for name in ("pair_weight", "pair_weight_next"):
            getattr(self, name).numpy()[: model.pair_count][cut] = (0.5, 1.0)
        self.pair_softening.numpy()[: model.pair_count][cut] = 0.5

    # ---------------------------------------------------------------- host side

    @classmethod
    def _broken_by_particle(cls, model, host):
        """Each particle's broken fraction of its pairs (0..1) and the dominant mode of its broken pairs
        (0 none, 1 tensile, 2 shear: the mode of the facet that cut them)."""
        n = model.particle_count
        owner, _ = pair_ends(model)
        broken = host["pair_softening"] >= 1.0
        degree = np.maximum(np.bincount(owner, minlength=n), 1)
        fraction = np.bincount(owner, weights=broken, minlength=n) / degree
        mode = host["particle_damage"][host["pair_facet"][broken]]
        tensile = np.bincount(owner[broken], weights=mode == 1, minlength=n)
        shear = np.bincount(owner[broken], weights=mode == 2, minlength=n)
        dominant = np.where(fraction > 0, np.where(shear > tensile, 2, 1), 0).astype(np.int32)
        return fraction.astype(np.float32), dominant

    @classmethod
    def damage_field(cls, model, host):
        """The broken fraction of the particle's pairs."""
        return cls._broken_by_particle(model, host)[0]

    @classmethod
    def frame_fields(cls, model, host):
        """`damage_mode` the dominant mode of the particle's broken pairs; `facet_mode`, `facet_normal`
        the particle's own crack facet (0 / zero: none)."""
        mode = host["particle_damage"].astype(np.int32)
        facet = (mode != 0)[:, None]
        return {"damage_mode": cls._broken_by_particle(model, host)[1], "facet_mode": mode,
                "facet_normal": np.where(facet, host["particle_facet_normal"], 0.0).astype(np.float32)}

    @classmethod
    def crack_points(cls, model, host):
        """The broken pairs, each once, as points at the current midpoint of the pair [m], with the
        normal of the facet that cut them, its mode (1 tensile, 2 shear), the time the facet formed and
        the time the pair broke [s]."""
        owner, idx = pair_ends(model)
        sel = np.flatnonzero((host["pair_softening"] >= 1.0) & (owner < idx))
        i, j = owner[sel], idx[sel]
        x = model.reference_positions_host.astype(np.float64) + host["particle_displacement"]
        facet = host["pair_facet"][sel]
        return {
            "points": 0.5 * (x[i] + x[j]),
            "normal": host["particle_facet_normal"][facet].astype(np.float32),
            "mode": host["particle_damage"][facet].astype(np.int32),
            "facet_time": host["particle_damage_time"][facet].astype(np.float32),
            "break_time": host["pair_break_time"][sel].astype(np.float32),
        }

    @classmethod
    def pair_state(cls, model, host):
        """Each pair's softening q (broken at 1) and the mode of the facet that cut it (0: none)."""
        damage = host["particle_damage"]
        facet = host["pair_facet"][: model.pair_count]
        cut = facet < damage.size  # kernels/facets.py NO_FACET marks the pairs no facet cut
        return host["pair_softening"][: model.pair_count], np.where(cut, damage[np.where(cut, facet, 0)], 0)
