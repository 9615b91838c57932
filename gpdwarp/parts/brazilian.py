"""The Brazilian test (the ISRM suggested method for the tensile strength, 1978): a disc loaded across a diameter
by two rigid flat platens, or by the ISRM's curved jaws of 1.5 times the disc's radius, closing on it.

Compression-positive loads as the lab reads them: P the platens' force, sigma_t = 2 P / (pi D t) the indirect
tensile strength at the peak. Hondros (1959) gives the elastic stresses of a disc loaded by a radial pressure
over an arc 2 alpha at each end; at the centre (plane stress), with sigma_BD = 2 P / (pi D t):

    sigma_x (across the loaded diameter, tension) = sigma_BD (sin 2 alpha - alpha) / alpha
    sigma_y (along it, compression)               = sigma_BD (sin 2 alpha + alpha) / alpha

both -> sigma_BD and 3 sigma_BD as alpha -> 0, the point load. The lattice's disc is a staircase: a flat
platen touches its outermost row (the contact width the run reports), from which alpha = asin(w / D).
"""

from __future__ import annotations

import math

import numpy as np

from gpdwarp.core.energy import energies
from gpdwarp.core.geometry import Placement, circle_outline_surface, disc
from gpdwarp.core.material import Material
from gpdwarp.core.model import Cylinder, ModelBuilder, Plane
from gpdwarp.kernels.material import hoek_brown_3d_index
from gpdwarp.parts.probes import plane_reaction

# the ISRM's curved jaws: their radius over the disc's
JAW_RADIUS_RATIO = 1.5


def disc_between_platens(diameter: float, thickness: float, dx: float, speed: float, ramp_time: float,
                         jaws: bool = False, material: Material | None = None, placement: Placement | None = None,
                         outline: bool = False, cushion: float | None = None, faces_held: bool = False):
    """The disc (its axis along z, centred at x = y = 0, z from 0 to its thickness), loaded along y: two flat
    platens on its top and bottom rows, or (jaws) two concave cylinders of radius 1.5 R touching its top and
    bottom, each closing at speed / 2 after a ramp of ramp_time. Returns (builder, positions, probe).

    Jaws only: `outline` makes the disc touch them with its circle, not its staircase
    (geometry.circle_outline_surface); `cushion` [Pa/m] is the stiffness per area of a cushion between each jaw
    and the disc (modulus / thickness), its surface the jaw's circle (None: the penalty, nearly rigid).

    `faces_held`: two fixed rigid free-slip planes on the disc's faces (z = 0 and t) keep them from moving out, so
    that a thin slice stands for the middle of a thick disc, in plane strain (its faces, which a disc under load
    pushes out wherever its in-plane mean stress is compressive: nearly everywhere, the centre and the contacts
    included). A slice with free faces is in plane stress, which under a contact takes away the confinement along
    the axis that a thick disc's middle has. Measured at the elastic centre: sigma_z 0.91 of nu (sigma_x + sigma_y)
    on 8 layers, 0.81 on 4 (the planes' penalty compliance and the faces' truncated kernels, both as 1 / layers;
    tests/test_brazilian.py)."""
    placement = placement or Placement()
    builder = ModelBuilder(material or Material(), dx, origin=(0.0, 0.0, 0.0))
    native = disc(diameter, thickness, dx)
    builder.add_particles(native)
    top = float(native[:, 1].max()) + 0.5 * dx
    bottom = float(native[:, 1].min()) - 0.5 * dx
    half = 0.5 * speed
    if (outline or cushion is not None) and not jaws:
        raise ValueError("outline and cushion are accepted with the jaws only (the flat platens press the lattice's "
                         "top and bottom rows)")
    if jaws:
        radius = JAW_RADIUS_RATIO * 0.5 * diameter
        if outline:
            # each jaw's circle touches the disc's circle at its top (bottom) at t = 0
            builder.set_contact_surface(*circle_outline_surface(native, 0.5 * diameter, dx))
            top_axis, bottom_axis = 0.5 * diameter - radius, radius - 0.5 * diameter
        else:
            # the jaws' axes so that each circle just touches the staircase disc at t = 0: every particle (radius
            # dx / 2) within it, the outermost ones on it, y_c = max over the particles of y - sqrt((R - r)^2 - x^2)
            reach = radius - 0.5 * dx
            x, y = native[:, 0], native[:, 1]
            under = np.abs(x) < reach
            chord = np.sqrt(reach**2 - x[under] ** 2)
            top_axis = float(np.max(y[under] - chord))
            bottom_axis = float(np.min(y[under] + chord))
        bodies = [builder.add_cylinder(Cylinder("top", (0.0, top_axis, 0.0), (0.0, 0.0, 1.0), radius,
                                                velocity=(0.0, -half, 0.0), ramp_time=ramp_time, inside=True,
                                                stiffness_per_area=cushion)),
                  builder.add_cylinder(Cylinder("bottom", (0.0, bottom_axis, 0.0), (0.0, 0.0, 1.0), radius,
                                                velocity=(0.0, half, 0.0), ramp_time=ramp_time, inside=True,
                                                stiffness_per_area=cushion))]
    else:
        bodies = [builder.add_plane(Plane("top", (0.0, top, 0.0), (0.0, -1.0, 0.0), velocity=(0.0, -half, 0.0),
                                          ramp_time=ramp_time)),
                  builder.add_plane(Plane("bottom", (0.0, bottom, 0.0), (0.0, 1.0, 0.0), velocity=(0.0, half, 0.0),
                                          ramp_time=ramp_time))]
    if faces_held:
        hold_faces(builder, native, dx)
    builder.place(placement)
    positions = builder.positions
    probe = BrazilianProbe(positions, placement, dx, bodies, jaws, diameter, thickness)
    return builder, positions, probe


def hold_faces(builder: ModelBuilder, native: np.ndarray, dx: float) -> None:
    """Fixed rigid free-slip planes on the faces of a disc whose axis is z (native positions, before placement):
    the particles' outer faces just touch them (disc_between_platens, `faces_held`)."""
    front, back = float(native[:, 2].max()) + 0.5 * dx, float(native[:, 2].min()) - 0.5 * dx
    builder.add_plane(Plane("front", (0.0, 0.0, front), (0.0, 0.0, -1.0)))
    builder.add_plane(Plane("back", (0.0, 0.0, back), (0.0, 0.0, 1.0)))


class BrazilianProbe:
    """Measures a Brazilian test: the load P (the mean of the two platens' forces), sigma_BD = 2 P / (pi D t),
    the contact width (the x extent of the top platen's contact, plus a cell), and the stress at the centre (the
    mean over the particles within a spacing of the disc's axis, compression positive along the load)."""

    def __init__(self, positions, placement: Placement, dx: float, bodies, jaws: bool, diameter: float,
                 thickness: float):
        self.placement, self.dx, self.bodies, self.jaws = placement, dx, bodies, jaws
        self.diameter, self.thickness = diameter, thickness
        native = placement.native_points(positions)
        self.native_x = native[:, 0]
        self.centre = np.hypot(native[:, 0], native[:, 1]) <= 1.0 * dx + 1e-12
        self.load_axis, self.across_axis, self.thickness_axis = placement.axis(1), placement.axis(0), placement.axis(2)

    def force(self, model, host, k: int) -> float:
        body = self.bodies[k]
        if not self.jaws:
            return plane_reaction(model, host, body.name)
        c = model.cylinders.index(body)
        return float(np.sum(np.abs(host["cylinder_force"][:, c, self.load_axis]), dtype=np.float64))

    def contact(self, model, host) -> np.ndarray:
        """The particles the top platen (or jaw) pushes."""
        body = self.bodies[0]
        if not self.jaws:
            return host["plane_force"][:, model.plane_index(body.name)] > 0.0
        c = model.cylinders.index(body)
        return np.linalg.norm(host["cylinder_force"][:, c], axis=1) > 0.0

    def measure(self, model, host: dict, time: float) -> dict:
        top, bottom = self.force(model, host, 0), self.force(model, host, 1)
        load = 0.5 * (top + bottom)
        touching = self.contact(model, host)
        width = float(np.ptp(self.native_x[touching])) + self.dx if touching.any() else 0.0
        sigma = host["particle_stress"][self.centre].astype(np.float64).mean(axis=0)
        row = {
            "platen_force": top,
            "support_force": bottom,
            "load": load,
            "splitting_stress": 2.0 * load / (math.pi * self.diameter * self.thickness),
            "contact_width": width,
            # tension-positive stress across the loaded diameter; compression-positive along it
            "centre_stress_across": float(sigma[self.across_axis, self.across_axis]),
            "centre_compressive_stress_along": float(-sigma[self.load_axis, self.load_axis]),
            "centre_stress_through": float(sigma[self.thickness_axis, self.thickness_axis]),
        }
        row.update(energies(model, host))
        return row


def hondros_centre(sigma_bd: float, contact_width: float, diameter: float) -> tuple[float, float]:
    """(sigma_x tension-positive, sigma_y compression-positive) [Pa] at the centre of a disc under sigma_BD with
    the load spread over a contact of width w (Hondros 1959; module docstring): alpha = asin(w / D)."""
    alpha = math.asin(min(1.0, max(contact_width, 1e-12) / diameter))
    return (sigma_bd * (math.sin(2.0 * alpha) - alpha) / alpha, sigma_bd * (math.sin(2.0 * alpha) + alpha) / alpha)


def centre_strength(material: Material, contact_width: float, diameter: float, through: float = 0.0) -> float:
    """The sigma_BD [Pa] at which the Hondros centre stress meets the 3D Hoek-Brown criterion of a particle at the
    Weibull scale: the test's tensile strength if it fails at the centre. through: the stress along the disc's
    axis over sigma_BD, tension positive (0: plane stress, Hondros's; a thick disc's centre has some)."""
    tx, cy = hondros_centre(1.0, contact_width, diameter)
    return scaled_strength(material, (cy, -through, -tx))


def scaled_strength(material: Material, compressive: tuple) -> float:
    """The scale at which the compression-positive principal stresses `compressive` (per unit scale) meet the 3D
    Hoek-Brown criterion of a particle at the Weibull scale (bisection; the index rises with the scale)."""
    s1, s2, s3 = sorted(compressive, reverse=True)

    def index(scale: float) -> float:
        return float(hoek_brown_3d_index(s1 * scale, s2 * scale, s3 * scale, material.sigma_c, material.hb_m,
                                         material.hb_s))

    lo, hi = 0.0, material.sigma_c
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if index(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
