"""The cheapest kernel that visits every neighbour pair once: the speed floor of a pair pass.

It reads each neighbour's vec3 and sums it, nothing else; `gpdwarp bench` reports the full
step as a multiple of two such passes (one gather for stress, one for forces).
"""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def pair_pass_floor(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    values: wp.array[wp.vec3],
    # outputs
    out: wp.array[wp.vec3],
):
    i = wp.tid() + particle_offset
    acc = wp.vec3(0.0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        acc += values[neighbour_indices[k]]
    out[i] = acc
