"""Hash-grid neighbour lists against a brute-force O(N^2) search."""

import numpy as np
import pytest
import warp as wp

from gpdwarp.core.geometry import cuboid
from gpdwarp.kernels.neighbours import brute_force_neighbours, build_neighbour_list


@pytest.mark.parametrize(
    "size, origin",
    [
        ((0.020, 0.020, 0.020), (0.0, 0.0, 0.0)),  # cube in the positive octant
        ((0.030, 0.012, 0.008), (-0.051, -0.017, -0.003)),  # non-cubic box at negative coordinates
        ((0.010, 0.024, 0.014), (-0.005, 0.001, -0.007)),  # straddling the origin
    ],
)
def test_neighbour_lists_equal_brute_force(device, size, origin, rng):
    dx = 2.0e-3
    points = cuboid(size, dx, origin)
    # jitter so that no pair sits at a lattice distance exactly on the radius
    points = points + rng.uniform(-0.2, 0.2, points.shape) * dx
    radius = 2.4 * dx
    offsets, indices = build_neighbour_list(wp.array(points.astype(np.float32), dtype=wp.vec3, device=device), radius)
    ref_offsets, ref_indices = brute_force_neighbours(points.astype(np.float32).astype(np.float64), radius)
    # exact equality: both are sorted lists of the same integer sets
    np.testing.assert_array_equal(offsets.numpy(), ref_offsets)
    np.testing.assert_array_equal(indices.numpy()[: len(ref_indices)], ref_indices)


def test_interior_lattice_particle_has_56_neighbours(device):
    """Support 2h = 2.4 dx on a cubic lattice: shells 6 + 12 + 8 + 6 + 24 = 56 (sqrt6 dx = 2.449 dx is out)."""
    dx = 1.0e-3
    points = cuboid((0.009, 0.009, 0.009), dx, (-0.0045, -0.0045, -0.0045))
    offsets, _ = build_neighbour_list(wp.array(points.astype(np.float32), dtype=wp.vec3, device=device), 2.4 * dx)
    centre = int(np.argmin(np.linalg.norm(points, axis=1)))
    o = offsets.numpy()
    assert o[centre + 1] - o[centre] == 56
