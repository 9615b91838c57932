"""What a user reads off a fracture run: damage statistics, fragments, initiation, peak, coalescence.

Definitions (also in docs/fracture.md):
- crack initiation: the first record at which the damaged fraction reaches
  INITIATION_FRACTION (0.1% of the particles; a single weak particle failing is noise, a
  cluster of them is a crack). The first failure of any particle is reported too.
- peak: the maximum compressive stress and the nominal strain at that record.
- coalescence: the first record at which the intact rock forms two or more fragments.
- failure mode label: from the share of shear among damaged particles at the end:
  below 25% "tensile splitting", 25% to 75% "mixed shear-tension", above 75% "shear".
"""

from __future__ import annotations

import numpy as np

from gpdwarp.fragments import DEFAULT_MIN_FRACTION, FragmentCounter

INITIATION_FRACTION = 1.0e-3
MIXED_MODE_BOUNDS = (0.25, 0.75)


def failure_mode_label(tensile: float, shear: float) -> str:
    total = tensile + shear
    if total <= 0.0:
        return "intact"
    share = shear / total
    if share < MIXED_MODE_BOUNDS[0]:
        return "tensile splitting"
    if share <= MIXED_MODE_BOUNDS[1]:
        return "mixed shear-tension"
    return "shear"


class FractureProbe:
    """Damage fractions every record; fragments every `fragment_interval` [s] of simulated time."""

    def __init__(self, model, fragment_interval: float, min_fraction: float = DEFAULT_MIN_FRACTION):
        self.counter = FragmentCounter(model, min_fraction)
        self.fragment_interval = fragment_interval
        self._next = 0.0
        self.last = {"labels": np.full(model.particle_count, 0, np.int32), "count": 1, "volumes": []}
        self._last_damaged = -1

    def fragments(self, damage: np.ndarray, pair_broken: np.ndarray | None = None) -> dict:
        # recount when the damage or the cut pairs changed: pairs are cut only once a failed
        # particle's release completes, after its damage code was set
        key = (int(np.count_nonzero(damage)), -1 if pair_broken is None else int(np.count_nonzero(pair_broken)))
        if key != self._last_damaged:
            self.last = self.counter(damage, pair_broken)
            self._last_damaged = key
        return self.last

    def measure(self, host: dict, time: float) -> dict:
        damage = host["particle_damage"]
        n = damage.size
        row = {
            "damaged_fraction": np.count_nonzero(damage) / n,
            "tensile_fraction": np.count_nonzero(damage == 1) / n,
            "shear_fraction": np.count_nonzero(damage == 2) / n,
        }
        if time + 1e-15 >= self._next:
            self.fragments(damage, host.get("pair_broken"))
            self._next = time + self.fragment_interval
        row["fragments"] = float(self.last["count"])
        return row


def summarize_fracture(history: list[dict], probe: FractureProbe, final_damage: np.ndarray,
                       final_pair_broken: np.ndarray | None = None) -> dict:
    t = np.array([r["time"] for r in history])
    stress = np.array([r["compressive_stress"] for r in history])
    strain = np.array([r["compressive_strain"] for r in history])
    damaged = np.array([r["damaged_fraction"] for r in history])
    frags = np.array([r["fragments"] for r in history])
    out = {}
    k_peak = int(np.argmax(stress))
    out.update(peak_stress=float(stress[k_peak]), peak_strain=float(strain[k_peak]), peak_time=float(t[k_peak]))
    first = np.flatnonzero(damaged > 0)
    out["first_damage_stress"] = float(stress[first[0]]) if first.size else None
    ini = np.flatnonzero(damaged >= INITIATION_FRACTION)
    if ini.size:
        k = int(ini[0])
        out.update(crack_initiation_stress=float(stress[k]), crack_initiation_strain=float(strain[k]),
                   crack_initiation_time=float(t[k]))
    else:
        out.update(crack_initiation_stress=None, crack_initiation_strain=None, crack_initiation_time=None)
    final = probe.counter(final_damage, final_pair_broken)
    co = np.flatnonzero(frags >= 2)
    if not co.size and final["count"] >= 2:
        co = np.array([len(history) - 1])  # split between the last fragment count and the end
    if co.size:
        k = int(co[0])
        out.update(coalescence_time=float(t[k]), coalescence_stress=float(stress[k]), coalescence_strain=float(strain[k]))
    else:
        out.update(coalescence_time=None, coalescence_stress=None, coalescence_strain=None)
    n = final_damage.size
    tensile = np.count_nonzero(final_damage == 1) / n
    shear = np.count_nonzero(final_damage == 2) / n
    out.update(
        fragments=final["count"],
        fragment_volumes=final["volumes"],
        fragment_min_fraction=probe.counter.min_fraction,
        damaged_fraction=tensile + shear,
        tensile_fraction=tensile,
        shear_fraction=shear,
        failure_mode=failure_mode_label(tensile, shear),
        initiation_threshold_fraction=INITIATION_FRACTION,
    )
    return out
