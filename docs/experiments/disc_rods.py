"""The Brazilian disc loaded by two rigid rods instead of flat platens: does a contact narrower than the lattice's
flat facet split the disc into two halves? (The issue "Tensile cracks that split the disc at any dx";
docs/brazilian.md, "With overtaken band cracks".)

The scene's disc and probe, its platens replaced by two convex rigid cylinders of radius R_ROD along the disc's
axis (line loading), each placed to touch the disc's nearest particles at t = 0 and closing at the scene's
speed / 2. Prints sigma_t, the contact width at half the peak, where and how the first failures lie, the share
failed at the end and by distance from the loaded diameter, and the separated pieces.

    python docs/experiments/disc_rods.py 2.5e-3                  # rods of 2.5 mm radius, the scene's defaults
    python docs/experiments/disc_rods.py 2.5e-3 "dx=1.25e-3"     # about 2 minutes on one core
    python docs/experiments/disc_rods.py --smoke                 # dx 5 mm for 40 us, a few seconds
"""

from __future__ import annotations

import argparse

import numpy as np

import gpdwarp  # noqa: F401
import gpdwarp.parts.brazilian as brazilian_parts
import gpdwarp.scenarios.brazilian as brazilian_scene
from gpdwarp.core.geometry import Placement, disc
from gpdwarp.core.material import Material
from gpdwarp.core.model import Cylinder, ModelBuilder
from gpdwarp.core.params import parse_assignments
from gpdwarp.run.runner import Run

SMOKE = (5.0e-3, "dx=5e-3 time_cap=40e-6")
BANDS = ((0.0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 0.6), (0.6, 1.01))


def disc_between_rods(rod_radius: float):
    """A stand-in for gpdwarp.parts.brazilian.disc_between_platens: the same disc, loaded by two rods."""

    def build(diameter, thickness, dx, speed, ramp_time, jaws=False, material=None, placement=None, outline=False,
              cushion=None, faces_held=False):
        placement = placement or Placement()
        builder = ModelBuilder(material or Material(), dx, origin=(0.0, 0.0, 0.0))
        native = disc(diameter, thickness, dx)
        builder.add_particles(native)
        # each rod's axis so that it just touches the staircase disc: every particle (radius dx / 2) outside it
        reach = rod_radius + 0.5 * dx
        x, y = native[:, 0], native[:, 1]
        under = np.abs(x) < reach
        chord = np.sqrt(reach**2 - x[under] ** 2)
        half = 0.5 * speed
        bodies = [builder.add_cylinder(Cylinder("top", (0.0, float(np.max(y[under] + chord)), 0.0), (0.0, 0.0, 1.0),
                                                rod_radius, velocity=(0.0, -half, 0.0), ramp_time=ramp_time)),
                  builder.add_cylinder(Cylinder("bottom", (0.0, float(np.min(y[under] - chord)), 0.0),
                                                (0.0, 0.0, 1.0), rod_radius, velocity=(0.0, half, 0.0),
                                                ramp_time=ramp_time))]
        if faces_held:
            brazilian_parts.hold_faces(builder, native, dx)
        builder.place(placement)
        positions = builder.positions
        # jaws = True: the probe reads the cylinders' forces and contacts
        probe = brazilian_parts.BrazilianProbe(positions, placement, dx, bodies, True, diameter, thickness)
        return builder, positions, probe

    return build


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rod_radius", type=float, nargs="?", default=2.5e-3, help="the rods' radius [m] (2.5e-3)")
    ap.add_argument("case", nargs="?", default="", help='the scene\'s parameters, e.g. "dx=1.25e-3"')
    ap.add_argument("--smoke", action="store_true", help=f"rods of {SMOKE[0]:g} m, {SMOKE[1]}")
    args = ap.parse_args(argv)
    if args.smoke:
        args.rod_radius, args.case = SMOKE
    brazilian_scene.disc_between_platens = disc_between_rods(args.rod_radius)
    scene = brazilian_scene.Brazilian(parse_assignments(args.case.split()))
    s = Run(scene, None, quiet=True).execute()
    code = scene._host["particle_damage"]
    x = scene.off_diameter / (0.5 * scene.p["diameter"])
    print(f"rods of radius {args.rod_radius * 1e3:g} mm, case '{args.case}': sigma_t {s['tensile_strength'] / 1e6:.2f} "
          f"MPa ({s.get('tensile_strength_over_centre_strength', float('nan')):.2f} of the centre strength for its "
          f"contact of {s['contact_width'] * 1e3:.1f} mm), first failures {100 * (s.get('first_failures_tensile') or 0.0):.0f}% "
          f"tensile; failed {100 * s['damaged_fraction']:.1f}% ({100 * (s.get('damage_near_diameter') or 0.0):.0f}% of it within "
          f"0.2 R of the diameter); separated pieces {np.round(s.get('piece_shares_separated_at_end') or [], 3).tolist()}; "
          f"ledger {100 * s['energy_balance_error_min']:+.2f}..{100 * s['energy_balance_error_max']:+.2f}%")
    shares = []
    for lo, hi in BANDS:
        band = (x >= lo) & (x < hi)
        shares.append(f"{lo:g}-{min(hi, 1.0):g} " + (f"{100 * np.mean(code[band] != 0):.0f}%" if band.any() else "-"))
    print("failed by |x| / R: " + ", ".join(shares))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
