"""What two free halves of a Brazilian disc carry (issue "Tensile cracks that split the disc at any dx").

Runs the brazilian scene elastic (`damage_law=none`) twice under a case's parameters: the whole disc, and the disc
cut along its loaded diameter from rim to rim (a geometry.Slit on x = 0: no pair across it interacts, the two halves
touch and are pressed by the same platens). Printed at each load of the whole disc's loading (sigma_BD = 2 P / (pi D
t) of the whole disc at the same time, so at the same platen displacement): the cut disc's load over the whole one's,
and the rims' stress along the load (sigma_yy, tension positive: the outermost particles of the two rows next to y =
0, at mid-thickness, |x| > R - dx) over the whole disc's sigma_BD, for both discs. A straight-beam estimate of a
free half (its mid-section x from 0 to R carrying P / 2 at its inner edge, offset e = R / 2 from the section's centre)
puts the rim at (P / 2) / (R t) (6 e / R - 1) = pi sigma_BD(P) of tension; the script prints it beside the measured
value (docs/brazilian.md, "The halves break as arches").

    python docs/experiments/disc_halves.py "" --to 150e-6                 # the scene's disc, dx 2.5 mm
    python docs/experiments/disc_halves.py "dx=2.604e-3" --to 180e-6      # the narrow contact (0.1 D)
    python docs/experiments/disc_halves.py --smoke                        # dx 5 mm, a few seconds
"""

from __future__ import annotations

import argparse
import os

SMOKE_CASE = "dx=0.005 speed=3"
SMOKE_TO = 40e-6
# records printed, evenly over the loading
PRINTED = 8


def run(case: str, cut: bool, to: float, threads: int) -> dict:
    os.environ["GPDWARP_THREADS"] = str(threads)
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = getattr(wp, "LOG_WARNING", 30)
    import numpy as np

    import gpdwarp  # noqa: F401
    from gpdwarp.core.geometry import Slit
    from gpdwarp.core.params import parse_assignments
    from gpdwarp.run.runner import Run
    from gpdwarp.run.scene import placement_of
    from gpdwarp.scenarios import brazilian as scene_module

    settings = parse_assignments(case.split())
    # to `to` whatever the fragment graph sees (the cut disc is two pieces from the start: the scene's stop at the split)
    settings.update({"damage_law": "none", "time_cap": to, "settle_time": to, "stop_ratio": 0.0})
    scene = scene_module.Brazilian(settings)
    if cut:
        original = scene_module.disc_between_platens

        def cut_disc(*args, **kwargs):
            builder, positions, probe = original(*args, **kwargs)
            # the loaded diameter, rim to rim (the lattice has no column on x = 0); the scene's frame is native here
            builder.add_slit(Slit((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)))
            return builder, positions, probe

        scene_module.disc_between_platens = cut_disc
    rims = []
    measure = scene.measure

    def measure_rims(model, host, t):
        row = measure(model, host, t)
        rims.append((t, row["load"], float(np.mean(host["particle_stress"][scene.rim_index, 1, 1]))))
        return row

    p = scene.p
    scene.measure = measure_rims
    build = scene.build

    def build_and_find_rims(device):
        model, options = build(device)
        native = placement_of(p, "y").native_points(model.reference_positions_host)
        dx, radius = p["dx"], 0.5 * p["diameter"]
        z = np.unique(np.round(native[:, 2] / dx, 3)) * dx
        z0 = z[np.argmin(np.abs(z - np.median(z)))]
        scene.rim_index = np.flatnonzero((np.abs(native[:, 2] - z0) < 0.1 * dx) & (np.abs(native[:, 1]) < dx)
                                         & (np.abs(native[:, 0]) > radius - dx))
        return model, options

    scene.build = build_and_find_rims
    try:
        Run(scene, None, quiet=True).execute()
    finally:
        if cut:
            scene_module.disc_between_platens = original
    return {"rims": rims, "diameter": p["diameter"], "thickness": p["thickness"], "particles": len(scene.rim_index)}


def table(whole: dict, cut: dict) -> str:
    import numpy as np

    D, t = whole["diameter"], whole["thickness"]
    lines = ["| time (us) | whole disc: load (kN), sigma_BD (MPa) | cut disc's load / whole's | rim sigma_yy / sigma_BD: "
             "whole, cut | straight-beam estimate for the cut disc |", "|---|---|---|---|---|"]
    n = min(len(whole["rims"]), len(cut["rims"]))
    loaded = [k for k in range(n) if whole["rims"][k][1] > 0.05 * max(w[1] for w in whole["rims"][:n])]
    if not loaded:
        return "no load yet"
    for k in np.unique(np.linspace(loaded[0], n - 1, PRINTED).astype(int)):
        tw, pw, rw = whole["rims"][k]
        tc, pc, rc = cut["rims"][k]
        bd = 2.0 * pw / (np.pi * D * t)
        bd_cut = 2.0 * pc / (np.pi * D * t)
        lines.append(f"| {tw * 1e6:.1f} | {pw / 1e3:.2f}, {bd / 1e6:.2f} | {pc / pw:.3f} | {rw / bd:+.2f}, {rc / bd:+.2f} | "
                     f"{np.pi * bd_cut / bd:+.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("case", nargs="?", default="", help='brazilian parameters "key=value ..." ("" = the defaults)')
    ap.add_argument("--to", type=float, default=150e-6, help="simulated time [s] of both runs")
    ap.add_argument("--smoke", action="store_true", help=f"{SMOKE_CASE} to {SMOKE_TO * 1e6:g} us")
    args = ap.parse_args(argv)
    case, to = (SMOKE_CASE, SMOKE_TO) if args.smoke else (args.case, args.to)
    if args.smoke:
        whole, cut = run(case, False, to, 1), run(case, True, to, 1)
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(2) as pool:
            jobs = [pool.submit(run, case, c, to, 1) for c in (False, True)]
            whole, cut = (j.result() for j in jobs)
    print(f"case {case or '(defaults)'}: {whole['particles']} rim particles")
    print(table(whole, cut))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
