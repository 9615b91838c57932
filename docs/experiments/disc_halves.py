"""What two free halves of a Brazilian disc carry (issue "Tensile cracks that split the disc at any dx").

Runs the brazilian scene elastic (`damage_law=none`) twice under a case's parameters: the whole disc, and the disc
cut along its loaded diameter from rim to rim (a geometry.Slit on x = 0: no pair across it interacts, the two halves
touch and are pressed by the same platens). Printed at each load of the whole disc's loading (sigma_BD = 2 P / (pi D
t) of the whole disc at the same time, so at the same platen displacement): the cut disc's load over the whole one's,
and the rims' stress along the load (sigma_yy, tension positive: the outermost particles of the two rows next to y =
0, at mid-thickness, |x| > R - dx) over the whole disc's sigma_BD, for both discs. A straight-beam estimate of a
free half (its mid-section x from 0 to R carrying P / 2 at its inner edge, offset e = R / 2 from the section's centre)
puts the rim at (P / 2) / (R t) (6 e / R - 1) = pi sigma_BD(P) of tension; the script prints it beside the measured
value (docs/brazilian.md, "The halves break as arches"). Last, the share of each disc's particles at or past the 3D
Hoek-Brown criterion (the particle's own sigma_c; elastic, so nothing fails: how far past its strength each disc is
at that displacement), and where the cut disc's particles first reach it.

--dynamic adds a third run under the scene's damage law in which only the particles within dx of the loaded
diameter (its two columns) may fail: the disc splits along it and nowhere else. Printed from the split's start:
its load, the share failed, and the share of the halves' particles (beyond 2 dx of the diameter) at or past the
criterion, against the cut disc's at the same time: what the split's own dynamics add to what the halves carry.

    python docs/experiments/disc_halves.py "" --to 150e-6                 # the scene's disc, dx 2.5 mm
    python docs/experiments/disc_halves.py "dx=2.604e-3" --to 180e-6      # the narrow contact (0.1 D)
    python docs/experiments/disc_halves.py "omega=1000 thickness=0.02" --to 260e-6 --dynamic
    python docs/experiments/disc_halves.py --smoke                        # dx 5 mm, a few seconds
"""

from __future__ import annotations

import argparse
import os

SMOKE_CASE = "dx=0.005 speed=3"
SMOKE_TO = 40e-6
# records printed, evenly over the loading
PRINTED = 8


def run(case: str, cut: bool, to: float, threads: int, dynamic: bool = False) -> dict:
    os.environ["GPDWARP_THREADS"] = str(threads)
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = getattr(wp, "LOG_WARNING", 30)
    import numpy as np

    import gpdwarp  # noqa: F401
    from gpdwarp.core.geometry import Slit
    from gpdwarp.core.model import ModelBuilder
    from gpdwarp.core.params import parse_assignments
    from gpdwarp.run.runner import Run
    from gpdwarp.run.scene import placement_of
    from gpdwarp.scenarios import brazilian as scene_module

    settings = parse_assignments(case.split())
    # to `to` whatever the fragment graph sees (the cut disc is two pieces from the start: the scene's stop at the split)
    settings.update({"time_cap": to, "settle_time": to, "stop_ratio": 0.0})
    if not dynamic:
        # elastic: without the damage law, and so without its options
        settings = {k: v for k, v in settings.items() if k not in scene_module.LAW_OPTIONS}
        settings["damage_law"] = "none"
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
    first_over = []
    measure = scene.measure

    def measure_rims(model, host, t):
        row = measure(model, host, t)
        over = criterion_index(host["particle_stress"], model.sigma_c_host, model.material) >= 0.0
        rims.append((t, row["load"], float(np.mean(host["particle_stress"][scene.rim_index, 1, 1])), float(over.mean()),
                     float(over[scene.halves].mean()), row["damaged_fraction"]))
        if over.any() and not first_over:
            native = placement_of(p, "y").native_points(model.reference_positions_host)[over]
            first_over.append((t, row["load"], native[:, :2] / (0.5 * p["diameter"])))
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
        scene.halves = np.abs(native[:, 0]) > 2.0 * dx
        return model, options

    scene.build = build_and_find_rims
    finalize = ModelBuilder.finalize
    if dynamic:
        def finalize_diameter_only(builder, device=None, sigma_c=None, breakable=None):
            # only the two columns on the loaded diameter may fail (the scene's frame is native here)
            return finalize(builder, device, sigma_c=sigma_c, breakable=np.abs(builder.positions[:, 0]) < p["dx"])

        ModelBuilder.finalize = finalize_diameter_only
    runner = Run(scene, None, quiet=True)
    try:
        runner.execute()
    finally:
        ModelBuilder.finalize = finalize
        if cut:
            scene_module.disc_between_platens = original
    # the damage energy the ledger booked by each record, against G_I D t, what a clean split along the diameter dissipates
    split_energy = scene.material.fracture_energy * p["diameter"] * p["thickness"]
    booked = [(r["time"], r.get("damage_dissipation", 0.0) / split_energy) for r in runner.history]
    return {"rims": rims, "diameter": p["diameter"], "thickness": p["thickness"], "particles": len(scene.rim_index),
            "first_over": first_over[0] if first_over else None, "booked": booked}


def criterion_index(stress, sigma_c, material):
    """The 3D Hoek-Brown index per particle (kernels/material.py hoek_brown_3d_index, in numpy): >= 0 at or past it."""
    import numpy as np

    s3, s2, s1 = np.moveaxis(np.linalg.eigvalsh(-np.asarray(stress, np.float64)), -1, 0)  # compression positive
    sc = np.asarray(sigma_c, np.float64)
    tau = np.sqrt(((s1 - s2) / sc) ** 2 + ((s2 - s3) / sc) ** 2 + ((s3 - s1) / sc) ** 2) / 3.0
    return (4.5 * tau * tau + 3.0 / (2.0 * np.sqrt(2.0)) * material.hb_m * tau
            - material.hb_m * 0.5 * (s1 + s3) / sc - material.hb_s)


def table(whole: dict, cut: dict) -> str:
    import numpy as np

    D, t = whole["diameter"], whole["thickness"]
    lines = ["| time (us) | whole disc: load (kN), sigma_BD (MPa) | cut disc's load / whole's | rim sigma_yy / sigma_BD: "
             "whole, cut | straight-beam estimate for the cut disc | at or past the criterion: whole, cut |",
             "|---|---|---|---|---|---|"]
    n = min(len(whole["rims"]), len(cut["rims"]))
    loaded = [k for k in range(n) if whole["rims"][k][1] > 0.05 * max(w[1] for w in whole["rims"][:n])]
    if not loaded:
        return "no load yet"
    for k in np.unique(np.linspace(loaded[0], n - 1, PRINTED).astype(int)):
        tw, pw, rw, ow = whole["rims"][k][:4]
        tc, pc, rc, oc = cut["rims"][k][:4]
        bd = 2.0 * pw / (np.pi * D * t)
        bd_cut = 2.0 * pc / (np.pi * D * t)
        lines.append(f"| {tw * 1e6:.1f} | {pw / 1e3:.2f}, {bd / 1e6:.2f} | {pc / pw:.3f} | {rw / bd:+.2f}, {rc / bd:+.2f} | "
                     f"{np.pi * bd_cut / bd:+.2f} | {100 * ow:.1f}%, {100 * oc:.1f}% |")
    for name, d in (("whole", whole), ("cut", cut)):
        if d["first_over"] is None:
            lines.append(f"\nthe {name} disc: no particle at the criterion")
            continue
        t0, p0, xy = d["first_over"]
        lines.append(f"\nthe {name} disc's first particles at the criterion: {len(xy)} at {t0 * 1e6:.1f} us (its load "
                     f"{p0 / 1e3:.2f} kN), |x| / R {np.abs(xy[:, 0]).min():.2f}-{np.abs(xy[:, 0]).max():.2f}, "
                     f"|y| / R {np.abs(xy[:, 1]).min():.2f}-{np.abs(xy[:, 1]).max():.2f}")
    return "\n".join(lines)


def dynamic_table(split: dict, cut: dict) -> str:
    """The split-along-the-diameter run against the cut disc, from the split's first failure on."""
    import numpy as np

    rows, static = split["rims"], cut["rims"]
    start = next((k for k, r in enumerate(rows) if r[5] > 0.0), None)
    if start is None:
        return "\nthe diameter did not fail"
    done = next((k for k, r in enumerate(rows) if r[5] >= 0.99 * rows[-1][5]), len(rows) - 1)
    n = min(len(rows), len(static))
    lines = [f"\nsplit along the diameter only: its first failure at {rows[start][0] * 1e6:.1f} us (load "
             f"{rows[start][1] / 1e3:.2f} kN), 99% of its failures by {rows[done][0] * 1e6:.1f} us",
             "", "| time (us) | load (kN) | failed | halves at or past the criterion: split, cut disc |", "|---|---|---|---|"]
    for k in np.unique(np.linspace(max(start - 2, 0), n - 1, 2 * PRINTED).astype(int)):
        t, load, _, _, halves, failed = rows[k]
        lines.append(f"| {t * 1e6:.1f} | {load / 1e3:.2f} | {100 * failed:.1f}% | {100 * halves:.1f}%, "
                     f"{100 * static[k][4]:.1f}% |")
    booked = split["booked"]
    at_done = next((b for t, b in booked if t >= rows[done][0]), booked[-1][1])
    lines.append(f"\nthe damage energy the ledger booked, over G_I D t (a clean split's): {at_done:.2f} once 99% of the "
                 f"diameter had failed, {booked[-1][1]:.2f} at the end ({booked[-1][0] * 1e6:.1f} us)")
    after = [r[4] for r in rows[start:n]]
    lines.append(f"\nthe most of the halves at or past the criterion after the split's start: {100 * max(after):.1f}% "
                 f"(the cut disc at most {100 * max(r[4] for r in static[start:n]):.1f}% over the same time)")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("case", nargs="?", default="", help='brazilian parameters "key=value ..." ("" = the defaults)')
    ap.add_argument("--to", type=float, default=150e-6, help="simulated time [s] of every run")
    ap.add_argument("--smoke", action="store_true", help=f"{SMOKE_CASE} to {SMOKE_TO * 1e6:g} us, with --dynamic")
    ap.add_argument("--dynamic", action="store_true", help="a third run: the disc split along its diameter only, "
                    "under the scene's damage law")
    args = ap.parse_args(argv)
    case, to = (SMOKE_CASE, SMOKE_TO) if args.smoke else (args.case, args.to)
    dynamic = args.dynamic or args.smoke
    runs = [(False, False), (True, False)] + ([(False, True)] if dynamic else [])
    if args.smoke:
        results = [run(case, c, to, 1, d) for c, d in runs]
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(2) as pool:
            jobs = [pool.submit(run, case, c, to, 1, d) for c, d in runs]
            results = [j.result() for j in jobs]
    whole, cut = results[:2]
    print(f"case {case or '(defaults)'}: {whole['particles']} rim particles")
    print(table(whole, cut))
    if dynamic:
        print(dynamic_table(results[2], cut))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
