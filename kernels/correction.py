"""Reference kernel gradients per pair and the Bonet-Lok / Randles-Libersky correction matrix.

For particle i over its bonded neighbours j (both with interaction factor f > 0):

    M_i = sum_j V_j (X_j - X_i) (x) grad_i W_ij,    L_i = M_i^-1

so that grad u_i = [sum_j V_j (u_j - u_i) (x) grad_i W_ij] L_i is exact for any linear u,
also at free surfaces (the patch test). M_i is symmetric positive semi-definite; it is
inverted through its eigen-decomposition with each eigenvalue clamped from below at
CORRECTION_EIGENVALUE_FLOOR (an interior particle has M = I, a cuboid's corner has a
smallest eigenvalue of 0.24 at h = 1.2 dx), so that a neighbourhood emptied by
damage gives a bounded L instead of a singular one.
"""

import warp as wp

from gpdwarp.kernels.sph import kernel_gradient

wp.set_module_options({"enable_backward": False})

CORRECTION_EIGENVALUE_FLOOR = 0.05


@wp.kernel
def compute_pair_gradients(
    reference_position: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    smoothing_length: float,
    # outputs
    pair_gradient: wp.array[wp.vec3],
):
    """For the k-th pair (i, j): pair_gradient = V_j grad_i W(X_i - X_j) [1/m]."""
    i = wp.tid()
    xi = reference_position[i]
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        j = neighbour_indices[k]
        X_ij = xi - reference_position[j]
        pair_gradient[k] = particle_volume[j] * kernel_gradient(X_ij, smoothing_length)


@wp.func
def clamped_inverse_spd(m: wp.mat33d, floor: wp.float64):
    """Inverse of a symmetric positive semi-definite matrix, eigenvalues clamped below at `floor`.

    Where no eigenvalue is below the floor the exact inverse is returned (the Jacobi
    eigen-solver is accurate to about 1e-6 only, too coarse for the patch test).
    """
    Q, d = wp.eig3(m)
    if wp.min(d[0], wp.min(d[1], d[2])) > floor:
        return wp.inverse(m)
    one = wp.float64(1.0)
    inv = wp.vec3d(one / wp.max(d[0], floor), one / wp.max(d[1], floor), one / wp.max(d[2], floor))
    return Q * wp.diag(inv) * wp.transpose(Q)


@wp.func
def across(xi: wp.vec3, xk: wp.vec3, xj: wp.vec3):
    """The Gabriel test: j lies inside the sphere whose diameter is the pair (i, k), i.e. sees it under an
    obtuse angle, (X_i - X_j) . (X_k - X_j) < -0.01 |X_i - X_j| |X_k - X_j| (the margin keeps the right
    angles of the lattice bonded): a crack that j stands for lies across the pair."""
    a = xi - xj
    b = xk - xj
    return wp.dot(a, b) < -0.01 * wp.length(a) * wp.length(b)


@wp.kernel
def compute_correction(
    reference_position: wp.array[wp.vec3],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    particle_interaction: wp.array[float],
    particle_cuts: wp.array[wp.int32],
    eigenvalue_floor: float,
    # outputs
    particle_dirty: wp.array[wp.int32],
    pair_broken: wp.array[wp.uint8],
    particle_correction: wp.array[wp.mat33],
):
    """Where the bonded neighbourhood changed (particle_dirty[i] != 0): the pairs a released
    particle now cuts, then L_i over the remaining bonded pairs.

    A pair (i, k) is cut by a released particle j (f_j = 0, a neighbour of both) lying inside
    the sphere whose diameter is the pair, i.e. seeing the pair under an obtuse angle,
    (X_i - X_j) . (X_k - X_j) < -0.01 |X_i - X_j| |X_k - X_j| (the Gabriel test; the margin
    keeps the right angles of the lattice, pairs running alongside a crack, bonded): the crack
    that j stands for lies across the pair. Without this, pairs reaching
    over a one-particle damaged band would read the crack's opening as strain of the intact
    particles on either side, fail them, and widen the band without end. A particle with
    particle_cuts = 1 (the fault law's band crack, from its onset) cuts the pairs across it the same
    way while it stays in the sums: its neighbours read its own displacement, not the opening across it.
    """
    i = wp.tid()
    if particle_dirty[i] == 0:
        return
    particle_dirty[i] = 0
    start = neighbour_offsets[i]
    end = neighbour_offsets[i + 1]
    if particle_interaction[i] <= 0.0:
        particle_correction[i] = wp.identity(n=3, dtype=float)
        return
    xi = reference_position[i]
    released = int(0)
    for q in range(start, end):
        j = neighbour_indices[q]
        if particle_interaction[j] <= 0.0 or particle_cuts[j] != 0:
            released += 1
    for k in range(start, end):
        if released == 0:
            break  # nothing can cut a pair
        if pair_broken[k] != wp.uint8(0):
            continue  # broken for good
        xk = reference_position[neighbour_indices[k]]
        for q in range(start, end):
            j = neighbour_indices[q]
            if q != k and (particle_interaction[j] <= 0.0 or particle_cuts[j] != 0):
                if across(xi, xk, reference_position[j]):
                    pair_broken[k] = wp.uint8(1)
                    break
    # float64: L multiplies O(1) displacement gradients under rotation, see kernels/stress.py
    m = wp.mat33d(0.0)
    for k in range(start, end):
        j = neighbour_indices[k]
        if particle_interaction[j] > 0.0 and pair_broken[k] == wp.uint8(0):
            m += wp.mat33d(wp.outer(reference_position[j] - xi, pair_gradient[k]))
    m = (m + wp.transpose(m)) * wp.float64(0.5)
    particle_correction[i] = wp.mat33(clamped_inverse_spd(m, wp.float64(eigenvalue_floor)))


def launch_pair_gradients(model):
    wp.launch(
        compute_pair_gradients,
        dim=model.particle_count,
        inputs=[
            model.particle_reference_position,
            model.particle_volume,
            model.neighbour_offsets,
            model.neighbour_indices,
            model.smoothing_length,
        ],
        outputs=[model.pair_gradient],
        device=model.device,
    )


def launch_correction(model, solver):
    wp.launch(
        compute_correction,
        dim=model.particle_count,
        inputs=[
            model.particle_reference_position,
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_gradient,
            solver.particle_interaction,
            solver.particle_cuts,
            CORRECTION_EIGENVALUE_FLOOR,
        ],
        outputs=[solver.particle_dirty, solver.pair_broken, solver.particle_correction],
        device=model.device,
    )
