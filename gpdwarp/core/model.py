"""Model: the immutable reference configuration, built by ModelBuilder on one device."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from gpdwarp.core.geometry import sever_pairs
from gpdwarp.kernels import contact as contact_kernels
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import neighbours as neighbour_kernels
from gpdwarp.kernels.sph import SMOOTHING_LENGTH_RATIO, SUPPORT_FACTOR
from gpdwarp.core.material import Material
from gpdwarp.core.state import State

# Penalty stiffness of rigid planes, k = PLANE_PENALTY_FACTOR * E * dx. With the particle
# mass rho dx^3 the contact frequency is sqrt(10) c_0 / dx, stable under the CFL step of the
# solver; the compliance it adds is dx / (10 H) per plane (0.3% of a 60 mm specimen's at
# dx = 2 mm), and strain is measured on the specimen, not the platen, where that matters.
PLANE_PENALTY_FACTOR = 10.0
# Particle-particle contact (kernels/contact.py): range 0.8 dx, stiffness E dx. A particle
# may touch ~12 others; sqrt(12) c_0 / dx is still stable under the CFL step.
CONTACT_DISTANCE_RATIO = 0.8
CONTACT_PENALTY_FACTOR = 1.0
# A bar-end plane's update (kernels/contact.py update_bar_planes) sums the contact forces of the
# particles within this many dx of it at t = 0: the specimen's end layers, which the ucs scene
# keeps from failing; a particle from deeper inside would have to cross them to reach the bar.
BAR_CONTACT_DEPTH = 3.0


@dataclass
class Plane:
    """A rigid, free-slip plane: point [m], unit normal into the specimen, velocity [m/s], speed ramp time [s]."""

    name: str
    point: tuple
    normal: tuple
    velocity: tuple = (0.0, 0.0, 0.0)
    ramp_time: float = 0.0
    # the end of a bar (BarEnd) instead of a prescribed motion: velocity and ramp_time unused
    bar: "BarEnd | None" = None
    # the prescribed motion starts at this time [s] (a triaxial test's platens wait for the confinement)
    start_time: float = 0.0

    def travel(self, time: float) -> float:
        """Distance factor s(t) of the speed ramp, host side: the kernels' own ramped_travel
        (kernels/contact.py), called from Python (in float64 here, float32 on the device)."""
        return float(contact_kernels.ramped_travel(max(float(time) - float(getattr(self, "start_time", 0.0)), 0.0),
                                                   float(self.ramp_time)))

    def position(self, time: float) -> np.ndarray:
        return np.asarray(self.point, float) + np.asarray(self.velocity, float) * self.travel(time)


@dataclass
class PressureLoad:
    """A follower pressure [Pa] on the specimen's surface (kernels/pressure.py), rising over ramp_time [s] and then
    held; `faces`: None for the whole surface (a triaxial cell's oil all round), else a function of (positions
    [n, 3], the particles' reference area vectors [n, 3], outward) -> bool [n], the particles it loads."""

    name: str
    pressure: float
    ramp_time: float = 0.0
    faces: object = None


@dataclass
class BarEnd:
    """A plane that is the end of a 1D elastic bar (gpdwarp/parts/shpb.py): `kind` 'incident'
    (driven by the incident pulse, trapezoid of `amplitude` [m/s], `rise` [s], `duration` [s],
    kernels/contact.py incident_pulse) or 'transmitted', with the bar's impedance rho c A [N s/m]."""

    kind: str
    impedance: float
    amplitude: float = 0.0
    rise: float = 0.0
    duration: float = 0.0

    @property
    def mode(self) -> int:
        """kernels/contact.py's plane mode."""
        return {"incident": int(contact_kernels.PLANE_INCIDENT_BAR),
                "transmitted": int(contact_kernels.PLANE_TRANSMITTED_BAR)}[self.kind]


@dataclass
class Cylinder:
    """A rigid circular cylinder (support pin, roller, loading head) of infinite length.

    point [m] on its axis at t = 0, unit axis direction, radius [m], velocity [m/s] (it translates
    and does not rotate), speed ramp time [s] as for Plane, Coulomb friction coefficient (0:
    frictionless). Contact: kernels/contact.py apply_cylinder_contact.
    """

    name: str
    point: tuple
    axis: tuple
    radius: float
    velocity: tuple = (0.0, 0.0, 0.0)
    ramp_time: float = 0.0
    friction: float = 0.0
    # the name of a bar-end plane (Plane.bar) the cylinder is fixed to (the support pins on a
    # split Hopkinson bar's end, gpdwarp/parts/bend.py): it moves with that end along the
    # plane's normal, velocity and ramp_time unused; the end's update sums its forces
    bar: str | None = None
    # True: a concave surface that keeps the particles inside it (a curved loading jaw of the ISRM's
    # Brazilian test), False: a pin that keeps them outside
    inside: bool = False
    # the contact's normal stiffness per area of the particles' surface [Pa/m]: None, the penalty
    # (PLANE_PENALTY_FACTOR E / dx, nearly rigid); a cushion between the cylinder and the specimen (a
    # strip of cardboard or plywood) of modulus E_c and thickness t_c is E_c / t_c, an elastic layer
    # whose surface is the cylinder's (a Winkler foundation)
    stiffness_per_area: float | None = None

    # the same speed ramp as a plane's
    travel = Plane.travel
    position = Plane.position


class ModelBuilder:
    """Collects particles (on a lattice of spacing dx) and rigid planes, then finalises a Model."""

    def __init__(self, material: Material, dx: float, origin=None):
        self.material = material
        self.dx = float(dx)
        # the model origin [m] (Model: kernels see float32 offsets from it); None: the low corner
        # of the particles' cells, set by `place` to the placement's origin
        self.origin = None if origin is None else tuple(float(c) for c in origin)
        self._positions: list[np.ndarray] = []
        self.planes: list[Plane] = []
        self.cylinders: list[Cylinder] = []
        # a follower pressure on the free surface (PressureLoad), at most one
        self.pressure: PressureLoad | None = None
        # geometry.Slit: planar cuts (notches) whose crossing pairs are left out of the neighbour lists
        self.slits: list = []
        # the particles' contact surface with the cylinders (set_contact_surface), None: each particle a
        # sphere of radius dx / 2 with a face of dx^2
        self.contact_surface: tuple | None = None

    def add_particles(self, positions: np.ndarray) -> None:
        """Reference positions [m], shape [n, 3], each particle standing for a dx^3 cell."""
        self._positions.append(np.asarray(positions, dtype=np.float64).reshape(-1, 3))

    def add_plane(self, plane: Plane) -> Plane:
        n = np.asarray(plane.normal, float)
        plane.normal = tuple(n / np.linalg.norm(n))
        self.planes.append(plane)
        return plane

    def add_cylinder(self, cylinder: Cylinder) -> Cylinder:
        a = np.asarray(cylinder.axis, float)
        cylinder.axis = tuple(a / np.linalg.norm(a))
        self.cylinders.append(cylinder)
        return cylinder

    def add_pressure(self, load: PressureLoad) -> PressureLoad:
        if self.pressure is not None:
            raise ValueError(f"pressure {load.name!r}: the model has a pressure load already ({self.pressure.name!r})")
        self.pressure = load
        return load

    def add_slit(self, slit) -> None:
        """A geometry.Slit: reference pairs crossing it do not interact (a notch narrower than the kernel support)."""
        self.slits.append(slit)

    def set_contact_surface(self, offsets: np.ndarray, areas: np.ndarray) -> None:
        """Where and over what area each particle touches a rigid cylinder (kernels/contact.py).

        offsets [m], [n, 3]: from the particle's centre to its contact point, which then touches a cylinder as
        a sphere of radius dx / 2 centred there would (0: the centre, as without a surface); areas [m^2], [n]:
        the share of the specimen's surface the particle stands for (dx^2: a lattice face; 0: it never touches
        a cylinder). A staircase lattice cut from a curved body then presses the cylinders with the body's
        own outline: its surface particles' contact points on the outline, each over its share of it."""
        n = self.particle_count
        offsets = np.asarray(offsets, np.float64).reshape(-1, 3)
        areas = np.asarray(areas, np.float64).reshape(-1)
        if offsets.shape != (n, 3) or areas.shape != (n,):
            raise ValueError(f"contact surface: offsets {offsets.shape} and areas {areas.shape} are not accepted: "
                             f"({n}, 3) and ({n},), one row per particle")
        if not np.all(np.isfinite(offsets)) or np.any(~np.isfinite(areas) | (areas < 0.0)):
            raise ValueError("contact surface: offsets must be finite and areas finite and >= 0")
        self.contact_surface = (offsets, areas)

    @property
    def particle_count(self) -> int:
        return sum(len(p) for p in self._positions)

    @property
    def positions(self) -> np.ndarray:
        """All reference positions added so far [m], float64, shape [n, 3]."""
        return np.concatenate(self._positions) if self._positions else np.zeros((0, 3))

    def place(self, placement) -> None:
        """Move and turn everything built so far (particles, planes, cylinders, slits) by a
        geometry.Placement, built in the part's native frame; the model origin becomes the
        placement's origin, so the kernels compute on the native offsets."""
        self._positions = [placement.points(p) for p in self._positions]
        for body in self.planes:
            body.point, body.normal = placement.point(body.point), placement.vector(body.normal)
            body.velocity = placement.vector(body.velocity)
        for body in self.cylinders:
            body.point, body.axis = placement.point(body.point), placement.vector(body.axis)
            body.velocity = placement.vector(body.velocity)
        self.slits = [slit.placed(placement) for slit in self.slits]
        if self.contact_surface is not None:
            offsets, areas = self.contact_surface
            self.contact_surface = (placement.points(offsets) - np.asarray(placement.origin), areas)
        native = np.zeros(3) if self.origin is None else np.asarray(self.origin)
        self.origin = placement.point(native)

    def finalize(self, device=None, sigma_c: np.ndarray | None = None, breakable: np.ndarray | None = None) -> "Model":
        """Build the Model on `device`.

        Args:
            sigma_c: per-particle strength [Pa]; default the uniform material.sigma_c.
            breakable: per-particle bool, False for particles that never fail (default: all can fail).
        """
        positions = self.positions
        if len(positions) == 0:
            raise ValueError("the model has no particles")
        return Model(self.material, self.dx, positions, self.planes, device, sigma_c, breakable,
                     cylinders=self.cylinders, slits=self.slits, origin=self.origin, pressure=self.pressure,
                     contact_surface=self.contact_surface)


class Model:
    """Reference configuration: positions, volumes, masses, smoothing length, neighbour lists,
    per-particle strength and rigid planes, all on `device`.

    Coordinates: the host keeps the user's coordinates in float64 (reference_positions_host,
    the Plane and Cylinder objects) and the model `origin`; every device array of points holds
    float32 offsets from that origin (X - origin), so the rounding of a kernel's coordinates is
    that of the scene's own size, wherever the scene sits. Outputs (VTK, summaries) are in the
    user's coordinates.

    Attributes:
        origin: the model origin [m], float64 (3,): the builder's, else the low corner of the
            particles' cells.
        reference_positions_host: X [m], float64 [n, 3], the user's coordinates;
            reference_offsets_host: X - origin as the kernels see it, float32.
        particle_reference_position: X - origin [m], shape [particle_count], vec3.
        particle_volume: V = dx^3 [m^3]; particle_mass: rho V [kg].
        particle_sigma_c: intact-particle uniaxial compressive strength [Pa].
        particle_breakable: 1 where the damage law applies, 0 for particles that never fail.
        neighbour_offsets, neighbour_indices: CSR lists of pairs closer than 2h.
        pair_gradient: V_j grad_i W(X_i - X_j) [1/m] per pair, vec3.
    """

    def __init__(self, material, dx, positions, planes, device, sigma_c, breakable=None, cylinders=(), slits=(),
                 origin=None, pressure=None, contact_surface=None):
        self.device = wp.get_device(device)
        self.material = material
        self.dx = float(dx)
        self.smoothing_length = SMOOTHING_LENGTH_RATIO * self.dx
        self.support_radius = SUPPORT_FACTOR * self.smoothing_length
        positions = np.asarray(positions, np.float64)
        if origin is None:
            origin = positions.min(axis=0) - 0.5 * self.dx if len(positions) else np.zeros(3)
        self.origin = np.asarray(origin, np.float64).reshape(3)
        self.reference_positions_host = positions
        self.reference_offsets_host = (positions - self.origin).astype(np.float32)
        # contact radius, a hair under dx/2: float32 rounding of the offsets (8 ulp of the largest
        # one, which is the scene's size about its origin, not where it sits) must not make
        # planes touching a face push at t = 0
        extent = float(np.abs(self.reference_offsets_host).max()) if len(positions) else 0.0
        self.particle_radius = 0.5 * self.dx - 8.0 * float(np.finfo(np.float32).eps) * extent
        self.particle_count = n = len(positions)
        volume = np.full(n, self.dx**3, dtype=np.float32)
        if sigma_c is None:
            sigma_c = np.full(n, material.sigma_c)
        sigma_c = np.asarray(sigma_c, dtype=np.float64)
        if sigma_c.shape != (n,):
            raise ValueError(f"sigma_c has shape {sigma_c.shape}, expected ({n},)")
        self.sigma_c_host = sigma_c
        d = self.device
        self.particle_reference_position = wp.array(self.reference_offsets_host, dtype=wp.vec3, device=d)
        self.particle_volume = wp.array(volume, dtype=float, device=d)
        self.particle_mass_host = (volume * material.density).astype(np.float64)
        self.particle_mass = wp.array(volume * material.density, dtype=float, device=d)
        self.particle_sigma_c = wp.array(sigma_c.astype(np.float32), dtype=float, device=d)
        breakable = np.ones(n, bool) if breakable is None else np.asarray(breakable, bool)
        self.particle_breakable_host = breakable
        self.particle_breakable = wp.array(breakable.astype(np.int32), dtype=wp.int32, device=d)
        self.neighbour_offsets, self.neighbour_indices = neighbour_kernels.build_neighbour_list(
            self.particle_reference_position, self.support_radius, device=d
        )
        if slits:
            offsets, indices = sever_pairs(self.neighbour_offsets.numpy(), self.neighbour_indices.numpy(),
                                           self.reference_positions_host, slits)
            self.neighbour_offsets = wp.array(offsets, dtype=wp.int32, device=d)
            self.neighbour_indices = wp.array(indices if len(indices) else np.zeros(1, np.int32), dtype=wp.int32, device=d)
        self.pair_count = int(self.neighbour_offsets.numpy()[-1])
        self.pair_gradient = wp.zeros(max(self.pair_count, 1), dtype=wp.vec3, device=d)
        correction_kernels.launch_pair_gradients(self)

        self.planes = list(planes)
        self.plane_count = len(self.planes)
        rows = self.planes or [Plane("none", (0, 0, 0), (0, 0, 1))]
        self.plane_point = wp.array(self.offsets([p.point for p in rows]), dtype=wp.vec3, device=d)
        self.plane_normal = wp.array(np.array([p.normal for p in rows], np.float32), dtype=wp.vec3, device=d)
        self.plane_velocity = wp.array(np.array([p.velocity for p in rows], np.float32), dtype=wp.vec3, device=d)
        self.plane_ramp_time = wp.array(np.array([p.ramp_time for p in rows], np.float32), dtype=float, device=d)
        self.plane_start_time = wp.array(np.array([p.start_time for p in rows], np.float32), dtype=float, device=d)
        bars = [p.bar for p in rows]
        self.bar_count = sum(b is not None for b in bars[: self.plane_count])
        self.plane_mode = wp.array(np.array([0 if b is None else b.mode for b in bars], np.int32), dtype=wp.int32, device=d)
        self.plane_impedance = wp.array(np.array([1.0 if b is None else b.impedance for b in bars], np.float32),
                                        dtype=float, device=d)
        self.plane_pulse = wp.array(np.array([(0.0, 0.0, 0.0) if b is None else (b.amplitude, b.rise, b.duration)
                                              for b in bars], np.float32), dtype=wp.vec3, device=d)
        self.plane_stiffness = PLANE_PENALTY_FACTOR * material.youngs_modulus * self.dx
        self.contact_distance = CONTACT_DISTANCE_RATIO * self.dx
        self.contact_stiffness = CONTACT_PENALTY_FACTOR * material.youngs_modulus * self.dx
        self.cylinders = list(cylinders)
        self.cylinder_count = len(self.cylinders)
        names = [p.name for p in self.planes]
        for c in self.cylinders:
            if c.bar is not None and (c.bar not in names or self.planes[names.index(c.bar)].bar is None):
                raise ValueError(f"cylinder {c.name!r}: bar = {c.bar!r} is not accepted: the name of a bar-end plane, "
                                 f"one of {[p.name for p in self.planes if p.bar is not None]}")
            if c.bar is not None and c.friction:
                # the bar end's update (kernels/contact.py update_bar_planes) sums normal forces only
                raise ValueError(f"cylinder {c.name!r}: friction = {c.friction} is not accepted on a bar end: 0 "
                                 "(a pin fixed to a bar is frictionless)")
        # bar planes' candidate contacts, CSR by plane: the particles within BAR_CONTACT_DEPTH of
        # the plane (body -1) and of each cylinder fixed to it (body: its index) at t = 0
        offsets, index, body = [0], [], []
        for k, plane in enumerate(rows):
            if k < self.plane_count and plane.bar is not None:
                gap = (positions - np.asarray(plane.point)) @ np.asarray(plane.normal)
                near = np.flatnonzero(gap < BAR_CONTACT_DEPTH * self.dx)
                index.extend(near.tolist())
                body.extend([-1] * len(near))
                for c, cyl in enumerate(self.cylinders):
                    if cyl.bar == plane.name:
                        r = positions - np.asarray(cyl.point)
                        a = np.asarray(cyl.axis)
                        gap = np.linalg.norm(r - np.outer(r @ a, a), axis=1) - cyl.radius
                        near = np.flatnonzero(gap < BAR_CONTACT_DEPTH * self.dx)
                        index.extend(near.tolist())
                        body.extend([c] * len(near))
            offsets.append(len(index))
        self.bar_candidate_offsets = wp.array(np.array(offsets, np.int32), dtype=wp.int32, device=d)
        self.bar_candidate_index = wp.array(np.array(index or [0], np.int32), dtype=wp.int32, device=d)
        self.bar_candidate_body = wp.array(np.array(body or [-1], np.int32), dtype=wp.int32, device=d)

        rows = self.cylinders or [Cylinder("none", (0, 0, 0), (0, 0, 1), 0.0)]
        self.cylinder_point = wp.array(self.offsets([c.point for c in rows]), dtype=wp.vec3, device=d)
        self.cylinder_axis = wp.array(np.array([c.axis for c in rows], np.float32), dtype=wp.vec3, device=d)
        self.cylinder_radius = wp.array(np.array([c.radius for c in rows], np.float32), dtype=float, device=d)
        self.cylinder_velocity = wp.array(np.array([c.velocity for c in rows], np.float32), dtype=wp.vec3, device=d)
        self.cylinder_ramp_time = wp.array(np.array([c.ramp_time for c in rows], np.float32), dtype=float, device=d)
        self.cylinder_friction = wp.array(np.array([c.friction for c in rows], np.float32), dtype=float, device=d)
        self.cylinder_inside = wp.array(np.array([int(c.inside) for c in rows], np.int32), dtype=wp.int32, device=d)
        # the bar-end plane each cylinder is fixed to (kernels/contact.py), -1: its own prescribed motion
        self.cylinder_bar = wp.array(np.array([-1 if c.bar is None else names.index(c.bar) for c in rows], np.int32),
                                     dtype=wp.int32, device=d)
        self.cylinder_stiffness = PLANE_PENALTY_FACTOR * material.youngs_modulus * self.dx
        # per cylinder, its stiffness per particle face over the penalty's (exactly 1 for the penalty, so that a
        # model without cushions computes what it did before they existed)
        penalty_per_area = self.cylinder_stiffness / self.dx**2
        scale = [1.0 if c.stiffness_per_area is None else c.stiffness_per_area / penalty_per_area for c in rows]
        for c in self.cylinders:
            if c.stiffness_per_area is not None and not (np.isfinite(c.stiffness_per_area) and c.stiffness_per_area > 0):
                raise ValueError(f"cylinder {c.name!r}: stiffness_per_area = {c.stiffness_per_area} is not accepted: "
                                 "a positive stiffness per area [Pa/m], or None for the penalty")
            if c.bar is not None and c.stiffness_per_area is not None:
                raise ValueError(f"cylinder {c.name!r}: stiffness_per_area is not accepted on a bar end (the bar's "
                                 "update sums the penalty's forces)")
        self.cylinder_stiffness_scale_host = np.array(scale, np.float64)
        self.cylinder_stiffness_scale = wp.array(np.array(scale, np.float32), dtype=float, device=d)
        # the particles' contact surface with the cylinders (ModelBuilder.set_contact_surface): the offset from
        # the centre to the contact point and the particle's area over dx^2 (exactly 0 and 1 without one)
        offsets, weights = np.zeros((n, 3)), np.ones(n)
        if contact_surface is not None:
            if any(c.bar is not None for c in self.cylinders):
                raise ValueError("contact surface: not accepted with a cylinder fixed to a bar end (its update "
                                 "sums forces on the particles' centres)")
            offsets, areas = contact_surface
            weights = np.asarray(areas, np.float64) / self.dx**2
        self.particle_contact_offset_host = np.asarray(offsets, np.float64)
        self.particle_contact_weight_host = np.asarray(weights, np.float64)
        self.particle_contact_offset = wp.array(self.particle_contact_offset_host.astype(np.float32), dtype=wp.vec3,
                                                device=d)
        self.particle_contact_weight = wp.array(self.particle_contact_weight_host.astype(np.float32), dtype=float,
                                                device=d)
        self._pressure(pressure, positions)

    def offsets(self, points) -> np.ndarray:
        """Points [m] in the user's coordinates as the kernels see them: float32 offsets from the origin."""
        return (np.asarray(points, np.float64).reshape(-1, 3) - self.origin).astype(np.float32)

    def plane_index(self, name: str) -> int:
        for k, p in enumerate(self.planes):
            if p.name == name:
                return k
        raise KeyError(f"no plane named {name!r}; planes: {[p.name for p in self.planes]}")

    def cylinder_index(self, name: str) -> int:
        for k, c in enumerate(self.cylinders):
            if c.name == name:
                return k
        raise KeyError(f"no cylinder named {name!r}; cylinders: {[c.name for c in self.cylinders]}")

    @property
    def neighbours_per_particle(self) -> float:
        return self.pair_count / self.particle_count

    def _pressure(self, load, positions) -> None:
        """The pressure load's particles and their reference area vectors A_i = -V_i sum_j (L_i + L_j) V_j grad
        W_ij (the intact correction L, the force kernel's sum): the nodal forces of a uniform stress, so that
        -p A_i holds the discrete specimen in the homogeneous state sigma = -p I exactly (the patch test), where
        a pressure put on the lattice's staircase faces at the particles' centres, half a cell inside the
        surface, gives it about -p (1 - dx / (2 R)) laterally (10% less in a 50 mm core at dx 5 mm).
        Nonzero within the kernel's reach of the surface only; it sums to zero over the closed surface."""
        self.pressure = load
        area = np.zeros((len(positions), 3))
        if load is not None:
            off = self.neighbour_offsets.numpy()
            owner = np.repeat(np.arange(len(positions)), np.diff(off))
            other = self.neighbour_indices.numpy()[: off[-1]].astype(np.int64)
            g = self.pair_gradient.numpy()[: off[-1]].astype(np.float64)
            # the kernels' float32 offsets, not the float64 positions: L_i differs by 1e-6 between the two, and
            # the area of a face particle is a sum of terms ~100 times larger that cancel (2e-4 of p A residual)
            X = self.particle_reference_position.numpy().astype(np.float64)
            m = np.zeros((len(positions), 3, 3))
            np.add.at(m, owner, np.einsum("pi,pj->pij", X[other] - X[owner], g))
            L = np.linalg.inv(0.5 * (m + np.transpose(m, (0, 2, 1))))
            v = self.dx ** 3
            np.add.at(area, owner, -v * np.einsum("pij,pj->pi", L[owner] + L[other], g))
        # below 1e-5 dx^2 is round-off of the cancelling sums (1e-7..1e-5 dx^2 measured on a 50 mm core at dx
        # 5 mm); true areas reach down to 1e-4 dx^2 at the kernel's reach from the surface, and a cut at 1e-3
        # dx^2 left 2e-4 of p A unbalanced there
        loaded = np.linalg.norm(area, axis=1) > 1.0e-5 * self.dx ** 2
        if load is not None and load.faces is not None:
            loaded &= np.asarray(load.faces(positions, area), bool)
        index = np.flatnonzero(loaded)
        self.pressure_count = len(index)
        self.pressure_index_host = index
        self.pressure_area_host = area[index]
        self.pressure_index = wp.array(index.astype(np.int32) if len(index) else np.zeros(1, np.int32), dtype=wp.int32,
                                       device=self.device)
        self.pressure_area = wp.array(area[index].astype(np.float32) if len(index) else np.zeros((1, 3), np.float32),
                                      dtype=wp.vec3, device=self.device)

    def state(self) -> State:
        """A fresh State at rest in the reference configuration."""
        return State(self.particle_count, self.plane_count, self.device, cylinder_count=self.cylinder_count,
                     pressure_count=self.pressure_count)
