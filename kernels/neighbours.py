"""Fixed-radius neighbour search on a `wp.HashGrid`, returning CSR neighbour lists.

The hash grid returns candidate particles from the cells around a query point, not
only those inside the radius: every candidate is filtered by distance here. Each
particle's list is sorted by neighbour index so that the lists, and every sum over
them, are the same on any device and for any hash-grid layout.
"""

import numpy as np
import warp as wp

wp.set_module_options({"enable_backward": False})

HASH_GRID_DIM = 128


@wp.kernel
def count_neighbours(
    grid: wp.uint64,
    points: wp.array[wp.vec3],
    radius: float,
    # outputs
    neighbour_count: wp.array[wp.int32],
):
    i = wp.tid()
    p = points[i]
    r2 = radius * radius
    count = int(0)
    query = wp.hash_grid_query(grid, p, radius)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        if j != i:
            d = points[j] - p
            if wp.dot(d, d) < r2:
                count += 1
    neighbour_count[i] = count


@wp.kernel
def fill_neighbours(
    grid: wp.uint64,
    points: wp.array[wp.vec3],
    radius: float,
    neighbour_offsets: wp.array[wp.int32],
    # outputs
    neighbour_indices: wp.array[wp.int32],
):
    i = wp.tid()
    p = points[i]
    r2 = radius * radius
    start = neighbour_offsets[i]
    n = int(0)
    query = wp.hash_grid_query(grid, p, radius)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        if j != i:
            d = points[j] - p
            if wp.dot(d, d) < r2:
                # insertion sort keeps the list ordered by index
                k = start + n
                while k > start and neighbour_indices[k - 1] > j:
                    neighbour_indices[k] = neighbour_indices[k - 1]
                    k -= 1
                neighbour_indices[k] = j
                n += 1


def build_neighbour_list(points: wp.array, radius: float, device=None):
    """CSR neighbour lists of all pairs closer than `radius` [m].

    Args:
        points: particle positions [m], shape [particle_count], vec3.
        radius: search radius [m]; pairs at distance < radius are neighbours.

    Returns:
        (offsets, indices): int32 arrays of shape [particle_count + 1] and
        [pair_count]; the neighbours of particle i are indices[offsets[i]:offsets[i+1]],
        sorted ascending.
    """
    device = wp.get_device(device if device is not None else points.device)
    n = points.shape[0]
    grid = wp.HashGrid(HASH_GRID_DIM, HASH_GRID_DIM, HASH_GRID_DIM, device=device)
    grid.build(points, radius)
    counts = wp.zeros(n, dtype=wp.int32, device=device)
    wp.launch(count_neighbours, dim=n, inputs=[grid.id, points, radius], outputs=[counts], device=device)
    offsets = wp.zeros(n + 1, dtype=wp.int32, device=device)
    wp.utils.array_scan(counts, offsets[1:], inclusive=True)
    pair_count = int(offsets.numpy()[-1])
    indices = wp.zeros(max(pair_count, 1), dtype=wp.int32, device=device)
    wp.launch(fill_neighbours, dim=n, inputs=[grid.id, points, radius, offsets], outputs=[indices], device=device)
    return offsets, indices


def brute_force_neighbours(points: np.ndarray, radius: float):
    """O(N^2) reference in float64 NumPy for tests: same CSR layout as above."""
    d = points[:, None, :] - points[None, :, :]
    close = np.einsum("ijk,ijk->ij", d, d) < radius * radius
    np.fill_diagonal(close, False)
    counts = close.sum(axis=1)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    indices = np.nonzero(close)[1].astype(np.int32)
    return offsets, indices
