"""Reusable parts of bend tests: rigid support pins, a loading head, their force probe, and the
notched semi-circular bend (NSCB) specimen assembled from them.

Frame: the specimen's flat edge lies on y = 0, the load acts along -y from above, pins run along
z (the thickness). Forces in history are magnitudes along the load axis, positive pushing on the
specimen: head_force (the head, downwards) and support_force (the sum of the pins, upwards). In
quasi-static equilibrium they are equal; their difference is the specimen's inertia force.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from gpdwarp.core.geometry import Placement, lattice_notch, notch_slit, semicircular_disc
from gpdwarp.core.material import Material
from gpdwarp.core.energy import energies
from gpdwarp.parts.probes import plane_reaction
from gpdwarp.core.model import Cylinder, ModelBuilder, Plane

DOWN = np.array([0.0, -1.0, 0.0])


def add_supports(builder: ModelBuilder, span: float, radius: float, positions: np.ndarray, friction: float = 0.0):
    """Two fixed pins of `radius` [m] along z at x = +-span/2 under the specimen `positions`.

    Each pin is raised until it touches the nearest particle (radius dx/2): a lattice edge is a
    staircase, and a pin placed under the nominal edge would leave a gap of up to
    dx^2 / (8 (r + dx/2)) (60 um at dx = 2 mm) that the specimen must first cross as a free body.
    """
    reach = radius + 0.5 * builder.dx
    pins = []
    for name, side in (("support_left", -1.0), ("support_right", 1.0)):
        x = side * 0.5 * span
        near = np.abs(positions[:, 0] - x) < reach
        level = float(np.min(positions[near, 1] - np.sqrt(reach**2 - (positions[near, 0] - x) ** 2)))
        pins.append(builder.add_cylinder(Cylinder(name, (x, level, 0.0), (0.0, 0.0, 1.0), radius, friction=friction)))
    return pins


def add_loading_head(builder: ModelBuilder, level: float, speed: float, ramp_time: float = 0.0,
                     radius: float | None = None, friction: float = 0.0, x: float = 0.0):
    """The loading head, touching the specimen's top y = `level` [m] at t = 0 and moving down at `speed` [m/s].

    radius None: a flat bar end (a free-slip plane; `friction` must be 0, planes have none);
    otherwise a pin of that radius along z above x.
    """
    velocity = tuple(speed * DOWN)
    if radius is None:
        if friction:
            raise ValueError("a flat loading head is free-slip; give the head a radius for friction")
        return builder.add_plane(Plane("head", (x, level, 0.0), tuple(DOWN), velocity=velocity, ramp_time=ramp_time))
    return builder.add_cylinder(Cylinder("head", (x, level + radius, 0.0), (0.0, 0.0, 1.0), radius, velocity=velocity,
                                         ramp_time=ramp_time, friction=friction))


def rigid_contact_zone(positions: np.ndarray, bodies, depth: float) -> np.ndarray:
    """Particles whose centre lies within `depth` [m] of a rigid body's surface at t = 0 (planes, cylinders)."""
    near = np.zeros(len(positions), bool)
    for body in bodies:
        if isinstance(body, Cylinder):
            r = positions - np.asarray(body.point)
            a = np.asarray(body.axis)
            gap = np.linalg.norm(r - np.outer(r @ a, a), axis=1) - body.radius
        else:
            gap = (positions - np.asarray(body.point)) @ np.asarray(body.normal)
        near |= gap < depth
    return near


class BendProbe:
    """Head and support forces [N] along the load axis, head travel [m] and the energy terms [J].

    load_axis: the axis (0, 1, 2) the head moves along (the native y of a placed specimen)."""

    def __init__(self, head, supports, load_axis: int = 1):
        self.head = head
        self.supports = list(supports)
        self.load_axis = int(load_axis)

    def force(self, model, host: dict, body) -> float:
        """Force [N] that `body` exerts on the specimen, along the direction it loads it (head: down, pins: up)."""
        if isinstance(body, Plane):
            return plane_reaction(model, host, body.name)
        k = model.cylinder_index(body.name)
        fy = float(np.sum(host["cylinder_force"][:, k, self.load_axis], dtype=np.float64))
        return -fy if body is self.head else fy

    def measure(self, model, host: dict, time: float) -> dict:
        row = {
            "head_displacement": float(np.linalg.norm(self.head.velocity)) * self.head.travel(time),
            "head_force": self.force(model, host, self.head),
        }
        pins = {s.name: self.force(model, host, s) for s in self.supports}
        row["support_force"] = sum(pins.values())
        row.update({f"{name}_force": value for name, value in pins.items()})
        # planes' penalty energy; the runner's EnergyLedger adds the cylinders' (measure.cylinder_contact_energy)
        row.update(energies(model, host))
        return row


def notched_semicircular_bend(dx: float, diameter: float, thickness: float, notch_length: float, notch_width: float,
                              span: float, speed: float, ramp_time: float, support_radius: float,
                              head_radius: float | None = None, friction: float = 0.0,
                              material: Material | None = None, placement: Placement | None = None) -> SimpleNamespace:
    """NSCB specimen (geometry.semicircular_disc) on two pins, the head on the curved edge opposite the notch.

    The notch mid-plane is a Slit: pairs across it do not interact even where the notch gap is
    narrower than the kernel support. `friction` applies to the pins and to a pin head; the flat
    head is free-slip. Returns builder (finalize it with strengths), positions,
    head, supports, probe (BendProbe), notch_tip (x, y, z) [m], notch (lattice length, width) [m],
    top (native y of the loaded edge [m]), ligament (top minus notch length [m]), plane_axes (the
    axes of the native x-y plane) and the placement. `placement` (geometry.Placement) moves and
    turns the whole set-up after it is built in the native frame above; positions, bodies and
    notch_tip are then in the placed frame.
    """
    placement = placement or Placement()
    builder = ModelBuilder(material or Material(), dx, origin=(0.0, 0.0, 0.0))
    native = semicircular_disc(diameter, thickness, dx, notch_length, notch_width)
    builder.add_particles(native)
    builder.add_slit(notch_slit(notch_length, notch_width, dx))
    supports = add_supports(builder, span, support_radius, native, friction)
    top = float(native[:, 1].max()) + 0.5 * dx
    head = add_loading_head(builder, top, speed, ramp_time, head_radius, friction if head_radius else 0.0)
    # the P-wave's path from the head's contact point to the farther pin's, in the native frame
    reach = max(float(np.linalg.norm(np.array([0.0, top]) - np.array([s.point[0], s.point[1] + s.radius])))
                for s in supports)
    builder.place(placement)
    a, w = lattice_notch(notch_length, notch_width, dx)
    return SimpleNamespace(builder=builder, positions=builder.positions, head=head, supports=supports,
                           probe=BendProbe(head, supports, placement.axis(1)),
                           notch_tip=placement.point((0.0, a, 0.5 * thickness)), notch=(a, w),
                           top=top, ligament=top - a, wave_path=reach, placement=placement,
                           plane_axes=(placement.axis(0), placement.axis(1)))


def first_wave_arrival(setup: SimpleNamespace, p_wave_speed: float) -> float:
    """Time [s] for the P-wave from the head's contact point to reach the farther pin's contact point."""
    return setup.wave_path / p_wave_speed


def force_balance(history: list[dict], start: float, end: float) -> dict:
    """Largest and mean |head - supports| / head over rows with start <= time <= end (a dynamic-equilibrium check)."""
    rows = [r for r in history if start <= r["time"] <= end and r["head_force"] > 0.0]
    if not rows:
        return {"force_balance_max": None, "force_balance_mean": None, "force_balance_rows": 0}
    err = np.array([abs(r["head_force"] - r["support_force"]) / r["head_force"] for r in rows])
    return {"force_balance_max": float(err.max()), "force_balance_mean": float(err.mean()),
            "force_balance_rows": len(rows)}


def summarize_bend(history: list[dict], arrival_time: float) -> dict:
    """Peak head and support forces [N] and their times [s]; the force balance (force_balance) from the
    first wave's arrival at the pins to the peak head force, i.e. over the loading before the peak."""
    t = np.array([r["time"] for r in history])
    head = np.array([r["head_force"] for r in history])
    support = np.array([r["support_force"] for r in history])
    kh, ks = int(np.argmax(head)), int(np.argmax(support))
    out = {"peak_head_force": float(head[kh]), "peak_head_force_time": float(t[kh]),
           "peak_support_force": float(support[ks]), "peak_support_force_time": float(t[ks]),
           "first_wave_arrival_time": float(arrival_time)}
    out.update(force_balance(history, arrival_time, float(t[kh])))
    return out
