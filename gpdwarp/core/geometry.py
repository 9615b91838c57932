"""Specimen shapes as particle lattices: cell-centred cubic lattices of spacing dx, cut by shape masks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


AXIS_NAMES = "xyz"


def axis_index(axis) -> int:
    """0, 1, 2 for 'x', 'y', 'z' (or for 0, 1, 2)."""
    if isinstance(axis, str) and axis in AXIS_NAMES and len(axis) == 1:
        return AXIS_NAMES.index(axis)
    if isinstance(axis, (int, np.integer)) and 0 <= int(axis) <= 2:
        return int(axis)
    raise ValueError(f"axis {axis!r}: accepted are 'x', 'y', 'z' or 0, 1, 2")


@dataclass(frozen=True)
class Placement:
    """Where a part or scene sits in the user's coordinates: its native frame turned so that
    native axis k lies along axis (k + shift) % 3, then moved by `origin` [m].

    The turn is a cyclic permutation of the axes (a proper rotation by 0 or +-120 degrees about
    (1, 1, 1)): it maps the lattice onto itself without rounding and a box onto a box, and it
    keeps the particles in their native order, so a placed specimen has the same particles with
    the same Weibull draws in the same places. The model keeps `origin` in float64 and gives its
    kernels float32 offsets from it (gpdwarp/core/model.py), so a placed scene computes on the same
    numbers as at its origin.
    """

    origin: tuple = (0.0, 0.0, 0.0)
    shift: int = 0

    def __post_init__(self):
        origin = tuple(float(c) for c in self.origin)
        if len(origin) != 3 or not all(np.isfinite(origin)):
            raise ValueError(f"placement origin {self.origin!r}: accepted are three finite coordinates [m]")
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "shift", int(self.shift) % 3)

    @classmethod
    def onto(cls, native_axis, axis, origin=(0.0, 0.0, 0.0)) -> "Placement":
        """The placement that turns a part's `native_axis` (its loading axis) onto `axis`."""
        return cls(origin, (axis_index(axis) - axis_index(native_axis)) % 3)

    def axis(self, native_axis) -> int:
        """The axis that native axis `native_axis` lies along after the turn."""
        return (axis_index(native_axis) + self.shift) % 3

    @property
    def rotation(self) -> np.ndarray:
        """R with world = origin + R native."""
        return np.roll(np.eye(3), self.shift, axis=0)

    def vector(self, v) -> tuple:
        return tuple(float(c) for c in np.roll(np.asarray(v, np.float64), self.shift, axis=-1))

    def point(self, p) -> tuple:
        return tuple(float(c) for c in np.asarray(self.origin) + np.roll(np.asarray(p, np.float64), self.shift))

    def points(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(self.origin) + np.roll(np.asarray(X, np.float64), self.shift, axis=-1)

    def native_points(self, X: np.ndarray) -> np.ndarray:
        """The inverse of `points`."""
        return np.roll(np.asarray(X, np.float64) - np.asarray(self.origin), -self.shift, axis=-1)

    @property
    def is_identity(self) -> bool:
        return self.shift == 0 and not any(self.origin)


def lattice_counts(size, dx: float) -> np.ndarray:
    """Particles along each axis of a box of `size` [m]: round(size / dx), at least 1."""
    counts = np.rint(np.asarray(size, float) / dx).astype(int)
    return np.maximum(counts, 1)


def cuboid(size, dx: float, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Cell-centred lattice filling the box [origin, origin + size] [m]; shape [n, 3].

    The box is divided into round(size/dx) cells per axis, each holding one particle at
    its centre, so the particles' cells tile the box exactly (size is taken as counts * dx).
    """
    counts = lattice_counts(size, dx)
    axes = [origin[a] + (np.arange(counts[a]) + 0.5) * dx for a in range(3)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def face_layer(positions: np.ndarray, axis: int, side: str, dx: float) -> np.ndarray:
    """Boolean mask of the outermost particle layer on the `side` ('min' or 'max') of `axis`."""
    coord = positions[:, axis]
    edge = coord.min() if side == "min" else coord.max()
    return np.abs(coord - edge) < 0.25 * dx


# Discs, cylinders and the notched semi-circular bend specimen ------------------------------
#
# Same convention as `cuboid`: a cell-centred lattice of spacing dx whose cells each hold one
# particle at the centre, cut by a shape mask (cell kept when its centre lies inside the shape).
# Curved edges are therefore staircases of cell size dx; the volume converges as O(dx / R).
# The disc plane is x-y and the thickness runs along z over [0, round(thickness / dx) dx].


def _lattice_axis(lo: float, hi: float, dx: float, centred: bool) -> np.ndarray:
    """Cell centres on [lo, hi] with spacing dx; one centre on 0 if `centred`, else cell faces on 0."""
    shift = 0.0 if centred else 0.5 * dx
    k = np.arange(np.floor((lo - shift) / dx) - 1, np.ceil((hi - shift) / dx) + 2)
    return k * dx + shift


def _through_thickness(xy: np.ndarray, thickness: float, dx: float) -> np.ndarray:
    nz = int(lattice_counts([thickness], dx)[0])
    z = (np.arange(nz) + 0.5) * dx
    xyz = np.repeat(xy, nz, axis=0)
    return np.column_stack([xyz, np.tile(z, len(xy))])


def lattice_notch(notch_length: float, notch_width: float, dx: float) -> tuple[float, float]:
    """(length, width) [m] of a notch as the lattice cuts it: whole cells, round(size / dx) of them,
    at least one cell wide (a notch narrower than a cell is one cell wide; see `semicircular_disc`)."""
    if notch_length <= 0.0:
        return 0.0, 0.0
    rows = max(1, int(np.rint(notch_length / dx)))
    columns = max(1, int(np.rint(notch_width / dx)))
    return rows * dx, columns * dx


def semicircular_disc(diameter: float, thickness: float, dx: float, notch_length: float = 0.0,
                      notch_width: float = 0.0) -> np.ndarray:
    """Semi-circular disc with an optional straight notch, shape [n, 3] [m].

    The flat edge lies on y = 0 with its middle at x = 0, the curved edge on x^2 + y^2 = R^2, y > 0.
    The notch is cut from the middle of the flat edge along +y: the cells with |x| < w/2 and
    y < a, with (a, w) = lattice_notch(notch_length, notch_width, dx). The lattice is placed so
    that the notch removes whole columns symmetric about x = 0 (a cell centre on x = 0 for an odd
    number of columns, a cell face for an even one), hence the disc stays mirror-symmetric.

    The notch gap (w + dx between centres) is narrower than the kernel support 2.4 dx for a one-
    or two-cell notch: pairs across it stay neighbours unless severed by `notch_slit`.
    """
    radius = 0.5 * diameter
    a, w = lattice_notch(notch_length, notch_width, dx)
    columns = int(np.rint(w / dx)) if w > 0.0 else 1
    x = _lattice_axis(-radius, radius, dx, centred=columns % 2 == 1)
    y = (np.arange(int(np.ceil(radius / dx)) + 1) + 0.5) * dx
    gx, gy = np.meshgrid(x, y, indexing="ij")
    gx, gy = gx.ravel(), gy.ravel()
    keep = gx * gx + gy * gy < radius * radius
    if a > 0.0:
        keep &= ~((np.abs(gx) < 0.5 * w) & (gy < a))
    return _through_thickness(np.column_stack([gx[keep], gy[keep]]), thickness, dx)


def disc(diameter: float, thickness: float, dx: float, centre=(0.0, 0.0)) -> np.ndarray:
    """Full disc of `diameter` [m] in the x-y plane about `centre`, thickness along z; shape [n, 3]."""
    radius = 0.5 * diameter
    x = _lattice_axis(-radius, radius, dx, centred=False)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    gx, gy = gx.ravel(), gy.ravel()
    keep = gx * gx + gy * gy < radius * radius
    xy = np.column_stack([gx[keep] + centre[0], gy[keep] + centre[1]])
    return _through_thickness(xy, thickness, dx)


# circle_outline_surface: samples of the circle per lattice spacing of its length (each particle's share of the
# outline is then resolved to 1/64 of its arc)
OUTLINE_SAMPLES_PER_DX = 64


def circle_outline_surface(points: np.ndarray, radius: float, dx: float, centre=(0.0, 0.0)):
    """The contact surface (ModelBuilder.set_contact_surface) of a disc lattice (`disc`) whose outline is the
    circle of `radius` about `centre` in x-y: (offsets [n, 3] [m], areas [n] [m^2]).

    The lattice is a staircase within dx / 2 of the circle. Each point of the circle is given to the particle of
    its own layer (z) nearest to it in x-y; a particle's share of the outline is the arc it was given times the
    layer's dx, and its contact point is that arc's mean direction at radius - dx / 2 (the contact point touches
    as a sphere of radius dx / 2 does, so it touches where the circle does); the areas of those sum to 2 pi radius x
    (layers x dx), the lattice disc's side. Every other particle keeps the lattice's contact (its centre, a face of
    dx^2): it lies deeper than the surface particles and touches only once they are crushed away or the jaw has
    gone past the circle by more than its depth less dx / 2 (without that backstop a crushed contact lets the
    particles behind it through the jaw)."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    rel = points[:, :2] - np.asarray(centre, np.float64)
    r = np.hypot(rel[:, 0], rel[:, 1])
    offsets = np.zeros_like(points)
    areas = np.full(len(points), dx * dx)
    samples = max(64, int(np.ceil(2.0 * np.pi * radius / dx * OUTLINE_SAMPLES_PER_DX)))
    theta = (np.arange(samples) + 0.5) * (2.0 * np.pi / samples)
    ring = np.column_stack([np.cos(theta), np.sin(theta)])
    arc = 2.0 * np.pi * radius / samples
    layers = np.floor(points[:, 2] / dx + 1.0e-6).astype(np.int64)  # the lattice layers lie at (k + 1/2) dx
    # only the outer band can be nearest to the circle: a particle of the staircase lies within dx of it
    band = r > radius - 2.0 * dx
    for layer in np.unique(layers[band]):
        members = np.flatnonzero(band & (layers == layer))
        gap = radius * ring[:, None, :] - rel[members][None, :, :]
        nearest = members[np.argmin(np.einsum("skc,skc->sk", gap, gap), axis=1)]
        owners, counts = np.unique(nearest, return_counts=True)
        areas[owners] = counts * arc * dx
        for i in owners:
            direction = ring[nearest == i].sum(axis=0)
            direction /= np.linalg.norm(direction)
            offsets[i, :2] = (radius - 0.5 * dx) * direction - rel[i]
    return offsets, areas


def cylinder(diameter: float, length: float, dx: float, axis: int = 2) -> np.ndarray:
    """Solid circular cylinder (a core), shape [n, 3] [m]: its axis along `axis` through the origin,
    from 0 to round(length / dx) dx along it (axis 1: a core standing on y = 0, loaded along y)."""
    xyz = disc(diameter, length, dx)
    order = {0: (2, 0, 1), 1: (0, 2, 1), 2: (0, 1, 2)}[axis]
    return xyz[:, order]


@dataclass
class Slit:
    """A planar cut of zero thickness: reference pairs whose segment crosses it are severed.

    The slit is the part of the plane through `point` with unit `normal` that lies in the box
    [lo, hi] (3-tuples [m], +-inf allowed). A pair (X_i, X_j) crosses it when X_i and X_j lie
    strictly on opposite sides of the plane and the crossing point lies in the box.
    """

    point: tuple
    normal: tuple
    lo: tuple = (-np.inf, -np.inf, -np.inf)
    hi: tuple = (np.inf, np.inf, np.inf)

    def placed(self, placement: "Placement") -> "Slit":
        """The slit moved and turned with `placement` (a box stays a box under an axis permutation)."""
        return Slit(placement.point(self.point), placement.vector(self.normal),
                    _box_corner(placement, self.lo), _box_corner(placement, self.hi))

    def severs(self, Xi: np.ndarray, Xj: np.ndarray) -> np.ndarray:
        """Boolean per pair, Xi and Xj of shape [pairs, 3]."""
        p, n = np.asarray(self.point, float), np.asarray(self.normal, float)
        di, dj = (Xi - p) @ n, (Xj - p) @ n
        crossing = di * dj < 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(crossing, di / (di - dj), 0.0)
        c = Xi + s[:, None] * (Xj - Xi)
        inside = np.all((c >= np.asarray(self.lo, float)) & (c <= np.asarray(self.hi, float)), axis=1)
        return crossing & inside


def _box_corner(placement: Placement, corner) -> tuple:
    """A box corner with infinite components, placed: infinities stay infinite, finite ones move."""
    c = np.roll(np.asarray(corner, np.float64), placement.shift)
    o = np.asarray(placement.origin)
    return tuple(float(v) if np.isinf(v) else float(v + oo) for v, oo in zip(c, o))


def box_segments(lo, hi) -> list:
    """The 12 edges of the axis-aligned box [lo, hi] [m], as [[p, q], ...] (an outline for the pictures)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    corners = [np.where(np.array(bits, bool), hi, lo) for bits in np.ndindex(2, 2, 2)]
    edges = []
    for a in range(8):
        for b in range(a + 1, 8):
            if bin(a ^ b).count("1") == 1:  # corners that differ along one axis
                edges.append([corners[a].tolist(), corners[b].tolist()])
    return edges


def notch_slit(notch_length: float, notch_width: float, dx: float) -> Slit:
    """The mid-plane x = 0 of the notch of `semicircular_disc`, from below the flat edge to its tip."""
    a, _ = lattice_notch(notch_length, notch_width, dx)
    # up to and including the tip: a pair crossing x = 0 exactly at y = a cuts the corner of the
    # notch's last removed cell (1% of dx absorbs float32 rounding of the reference positions)
    return Slit(point=(0.0, 0.0, 0.0), normal=(1.0, 0.0, 0.0), hi=(np.inf, a + 0.01 * dx, np.inf))


def sever_pairs(offsets: np.ndarray, indices: np.ndarray, positions: np.ndarray,
                slits) -> tuple[np.ndarray, np.ndarray]:
    """CSR neighbour lists (offsets [n + 1], indices) without the pairs that any slit severs.

    The test is symmetric in i and j, so the lists stay symmetric; the order within each
    particle's list is kept (it fixes the summation order of the kernels).
    """
    offsets = np.asarray(offsets, np.int64)
    indices = np.asarray(indices)[: offsets[-1]]
    owner = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    X = np.asarray(positions, np.float64)
    cut = np.zeros(len(indices), bool)
    for slit in slits:
        cut |= slit.severs(X[owner], X[indices])
    keep = ~cut
    counts = np.bincount(owner[keep], minlength=len(offsets) - 1)
    new_offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    return new_offsets, indices[keep].astype(np.int32)
