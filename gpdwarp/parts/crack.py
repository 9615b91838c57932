"""Crack-tip tracking from the damage field: tip position along a ligament, crack speed, initiation.

Definitions (docs/nscb.md):
- The crack is the set of damaged particles connected to the damage at the notch tip through
  damaged neighbours (pairs of the reference neighbour lists, model.neighbour_offsets /
  neighbour_indices, both particles damaged). "At the notch tip" is within `seed_radius`
  (default 2 dx) of the tip, measured in the specimen plane (the tip is a line through the
  thickness). Damage elsewhere (under a support, say) is not the crack until it links up.
- crack_tip_position: how far [m] the crack has run along the ligament: the largest
  (X - X_tip) . e over the crack particles, X their reference positions, e the unit vector
  from the notch tip towards the loading point; 0 before initiation. Damage elsewhere that
  links up with the crack (under a support, say) does not move the tip unless it lies
  farther along the ligament. Damage is irreversible, so the crack only grows and the
  position never decreases. crack_tip_x, crack_tip_y: where that particle is.
- crack_speed: the backward difference of consecutive positions over `speed_window`,
  (p(t) - p(t - W)) / W, i.e. the mean of the sample-to-sample speeds over the last W; it is
  dated at the end of the window, so it lags the crack by W / 2. The position moves in steps
  of about one particle spacing, so the speed is resolved to about dx / W (200 m/s at
  dx = 1 mm, W = 5 us). Samples before initiation count as position p at initiation: the jump
  from "no crack" to the first damaged particle, up to dx from the tip, is not motion.
- crack initiation time: the failure time (step resolution, from particle_damage_time) of the
  first particle to fail within seed_radius of the tip.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

DEFAULT_SPEED_WINDOW = 5.0e-6
SEED_RADIUS_SPACINGS = 2.0


class CrackTracker:
    """Samples the crack tip of a notch (or any seed point) from host copies of the state.

    Args:
        model: the Model (reference positions, neighbour lists, dx).
        tip: notch-tip point [m]; only its components on `plane_axes` are used.
        direction: the ligament's direction from the tip towards the loading point, in the plane (default +y).
        plane_axes: the two axes of the specimen plane (default x, y: thickness along z).
        seed_radius: damage within this in-plane distance [m] of the tip starts the crack (default 2 dx).
        speed_window: W [s] of the crack-speed difference.
    """

    def __init__(self, model, tip, direction=(0.0, 1.0), plane_axes=(0, 1), seed_radius: float | None = None,
                 speed_window: float = DEFAULT_SPEED_WINDOW):
        axes = list(plane_axes)
        self.tip = np.asarray(tip, np.float64)[axes]
        self.reference_xy = model.reference_positions_host.astype(np.float64)[:, axes]
        self.distance = np.linalg.norm(self.reference_xy - self.tip, axis=1)
        e = np.asarray(direction, np.float64)
        self.along = (self.reference_xy - self.tip) @ (e / np.linalg.norm(e))
        self.seed_radius = SEED_RADIUS_SPACINGS * model.dx if seed_radius is None else float(seed_radius)
        self.seed = self.distance <= self.seed_radius
        self.speed_window = float(speed_window)
        off = model.neighbour_offsets.numpy()
        idx = model.neighbour_indices.numpy()[: off[-1]]
        owner = np.repeat(np.arange(model.particle_count), np.diff(off))
        keep = owner < idx
        self.pair_i, self.pair_j = owner[keep], idx[keep]
        self.n = model.particle_count
        self.samples: list[tuple[float, float, bool]] = []  # (time, position, crack exists)
        self._cache = (-1, 0.0, -1)

    def crack(self, damage: np.ndarray) -> np.ndarray:
        """Boolean mask of the crack: damaged particles connected to damage at the tip."""
        damaged = damage != 0
        if not np.any(damaged & self.seed):
            return np.zeros(self.n, bool)
        both = damaged[self.pair_i] & damaged[self.pair_j]
        graph = coo_matrix((np.ones(int(both.sum()), np.int8), (self.pair_i[both], self.pair_j[both])),
                           shape=(self.n, self.n))
        _, comp = connected_components(graph, directed=False)
        return damaged & np.isin(comp, np.unique(comp[damaged & self.seed]))

    def tip_particle(self, damage: np.ndarray) -> tuple[float, int]:
        """(crack-tip position [m], index of the tip particle or -1)."""
        count = int(np.count_nonzero(damage))
        if count != self._cache[0]:
            crack = self.crack(damage)
            if crack.any():
                k = int(np.argmax(np.where(crack, self.along, -np.inf)))
                self._cache = (count, max(float(self.along[k]), 0.0), k)
            else:
                self._cache = (count, 0.0, -1)
        return self._cache[1], self._cache[2]

    def measure(self, host: dict, time: float) -> dict:
        position, k = self.tip_particle(host["particle_damage"])
        self.samples.append((float(time), position, k >= 0))
        return {
            "crack_tip_position": position,
            "crack_speed": self.speed(),
            "crack_tip_x": float(self.reference_xy[k, 0]) if k >= 0 else float("nan"),
            "crack_tip_y": float(self.reference_xy[k, 1]) if k >= 0 else float("nan"),
        }

    def speed(self) -> float:
        """(p(t) - p(t - W)) / W at the last sample [m/s], from the samples since initiation."""
        t = np.array([s[0] for s in self.samples])
        p = np.array([s[1] for s in self.samples])
        started = np.flatnonzero([s[2] for s in self.samples])
        if started.size == 0:
            return 0.0
        p = np.where(np.arange(p.size) < started[0], p[started[0]], p)
        back = np.flatnonzero(t <= t[-1] - self.speed_window * (1.0 - 1e-9))
        if back.size == 0:
            return 0.0
        j = int(back[-1])
        return float((p[-1] - p[j]) / (t[-1] - t[j]))

    def initiation(self, host: dict) -> dict:
        """Crack initiation time and the first failure anywhere, from the particles' failure times."""
        damage = host["particle_damage"]
        t_fail = host["particle_damage_time"].astype(np.float64)
        damaged = damage != 0
        out = {"crack_initiation_time": None, "first_damage_time": None, "first_damage_distance_from_tip": None}
        if damaged.any():
            t0 = float(t_fail[damaged].min())
            first = damaged & (t_fail <= t0)
            out["first_damage_time"] = t0
            out["first_damage_distance_from_tip"] = float(self.distance[first].max())
        at_tip = damaged & self.seed
        if at_tip.any():
            out["crack_initiation_time"] = float(t_fail[at_tip].min())
        return out


def summarize_crack(history: list[dict], tracker: CrackTracker, host: dict, ligament: float, dx: float) -> dict:
    """Crack figures of a run: initiation, peak and mean speed, ligament crossing.

    The crack has crossed the ligament once its tip is within 2 dx of the loaded edge, i.e.
    crack_tip_position >= ligament - 2 dx; the mean speed is the crossed distance over the time
    from initiation to crossing, free of the dx / W resolution of the sampled speed.
    """
    t = np.array([r["time"] for r in history])
    p = np.array([r["crack_tip_position"] for r in history])
    v = np.array([r["crack_speed"] for r in history])
    out = tracker.initiation(host)
    k = int(np.argmax(v))
    out.update(peak_crack_speed=float(v[k]), peak_crack_speed_time=float(t[k]), crack_tip_final=float(p[-1]),
               crack_speed_window=tracker.speed_window, ligament_length=float(ligament))
    crossed = np.flatnonzero(p >= ligament - 2.0 * dx)
    t0 = out["crack_initiation_time"]
    if crossed.size and t0 is not None:
        j = int(crossed[0])
        out.update(crack_crossing_time=float(t[j]), mean_crack_speed=float(p[j] / max(t[j] - t0, 1e-12)))
    else:
        out.update(crack_crossing_time=None, mean_crack_speed=None)
    return out
