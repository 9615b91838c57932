r"""What the Brazilian disc's particles carry across one row after its peak, and what its halves do after the split.

Runs the brazilian scene under a case's parameters (`key=value ...`, the scene's defaults unless said) and prints,
at every --every-th record between --from and --to (us), one stress component (xx: across the loaded diameter;
yy: along it; tension positive) of the particles of the lattice row nearest y = --row x R from the centre (one
layer at mid-thickness, |x| <= --half-width x dx), their damage d (0 where intact) and mode (t tensile, s shear),
with the load. At the end: the peak, the split (two pieces of at least 10% of the disc in the fragment graph), the
loss of the load (below stop_ratio, 30%, of its peak) and the end, with the share of the particles failed, the
damage energy and the kinetic energy at each; and the kinetic energy at the end: the share of it in the two
halves' translation (x < 0 and x > 0, each as one body) and their speed apart.

    python docs/experiments/disc_profile.py "dx=1.25e-3" --row 0 --component xx --from 150 --to 170
    python docs/experiments/disc_profile.py "dx=1.25e-3" --row 0.4 --component yy --from 150 --to 170
    python docs/experiments/disc_profile.py "dx=1.25e-3 mode_rule=strength fracture_toughness=0.6e6 omega=1000" \
        --from 200 --to 230
    python docs/experiments/disc_profile.py --smoke          # dx 5 mm, a few seconds
"""

from __future__ import annotations

import argparse
import os

SMOKE_CASE = "dx=0.005 speed=3"
# the scene's split: two fragments of at least this share of the disc (scenarios/brazilian.py SPLIT_SHARE)
SPLIT_PIECES = 2
# the damage code's modes (kernels/fault.py FAULT_TENSILE, FAULT_SHEAR): intact, tensile, shear
MODES = {0: " ", 1: "t", 2: "s"}


def run(case: str, row: float, component: str, t0: float, t1: float, half_width: float, every: int) -> dict:
    os.environ.setdefault("GPDWARP_THREADS", "2")
    import warp as wp

    wp.config.quiet = True
    import numpy as np

    import gpdwarp  # noqa: F401
    from gpdwarp.core.params import parse_assignments
    from gpdwarp.run.runner import Run
    from gpdwarp.run.scene import placement_of
    from gpdwarp.scenarios.brazilian import Brazilian

    scene = Brazilian(parse_assignments(case.split()))
    k = {"xx": 0, "yy": 1}[component]
    snaps = []
    original = scene.measure

    def measure(model, host, t):
        out = original(model, host, t)
        if t0 <= t * 1e6 <= t1:
            d = host["fault_damage"] if "fault_damage" in host else (host["particle_damage"] != 0).astype(float)
            snaps.append((t, out["load"], host["particle_stress"][:, k, k].copy(),
                          np.where(host["particle_damage"] != 0, d, 0.0), host["particle_damage"].copy()))
        return out

    scene.measure = measure
    r = Run(scene, None, quiet=True)
    summary = r.execute()
    model, host, p = r.model, scene._host, scene.p
    dx, radius = p["dx"], 0.5 * p["diameter"]
    native = placement_of(p, "y").native_points(model.reference_positions_host)
    z = np.unique(np.round(native[:, 2] / dx, 3))
    y = np.unique(np.round(native[:, 1] / dx, 3))
    z0 = z[np.argmin(np.abs(z - np.median(z)))] * dx  # one lattice layer at mid-thickness
    y0 = y[np.argmin(np.abs(y * dx - row * radius) - 1.0e-6 * y)] * dx  # the row nearest y = row x R, above on a tie
    sel = ((np.abs(native[:, 2] - z0) < 0.1 * dx) & (np.abs(native[:, 1] - y0) < 0.1 * dx)
           & (np.abs(native[:, 0]) <= half_width * dx))
    idx = np.flatnonzero(sel)
    idx = idx[np.argsort(native[idx, 0], kind="stable")]
    history = r.history
    peak = int(np.argmax([h["load"] for h in history]))
    split = next((h for h in history if h["split_pieces"] >= SPLIT_PIECES), None)
    loss = next((h for h in history[peak:] if h["load"] < p["stop_ratio"] * history[peak]["load"]), None)
    v = host["particle_velocity"].astype(np.float64)
    m = model.particle_mass_host.astype(np.float64)
    kinetic = 0.5 * float(np.sum(m * np.sum(v * v, axis=1)))
    halves, speeds = 0.0, []
    for side in (native[:, 0] < 0.0, native[:, 0] > 0.0):
        mean = np.sum(m[side, None] * v[side], axis=0) / np.sum(m[side])
        halves += 0.5 * float(np.sum(m[side])) * float(mean @ mean)
        speeds.append(mean[0])
    return {"case": case or "(defaults)", "x": native[idx, 0] / dx, "rows": snaps[::max(1, every)], "idx": idx, "y": y0 / radius,
            "peak": history[peak], "split": split, "loss": loss, "end": history[-1], "kinetic": kinetic,
            "halves": halves, "apart": speeds[1] - speeds[0], "summary": summary}


def report(out: dict, component: str) -> str:
    lines = [f"case {out['case']}: sigma_{component} (MPa) and d across the row at y = {out['y']:.3f} R, x / dx:",
             f"{'time, load':>19} | " + " ".join(f"{x:6.1f}" for x in out["x"])]
    for t, load, s, d, code in out["rows"]:
        lines.append(f"{t * 1e6:7.1f} us {load / 1e3:5.2f} kN | " + " ".join(f"{v / 1e6:6.1f}" for v in s[out["idx"]]))
        lines.append(f"{'d, mode':>19} | " + " ".join(f"{v:5.2f}{MODES.get(int(c), '?')}"
                                                     for v, c in zip(d[out["idx"]], code[out["idx"]])))
    for name in ("peak", "split", "loss", "end"):
        h = out[name]
        lines.append(f"{name}: " + ("none" if h is None else
                                    f"{h['time'] * 1e6:.1f} us, load {h['load'] / 1e3:.2f} kN, "
                                    f"failed {h['damaged_fraction']:.1%}, damage energy {h['damage_dissipation']:.4f} J, "
                                    f"kinetic {h['kinetic_energy']:.4f} J"))
    lines.append(f"strain energy at the peak {out['peak']['strain_energy']:.4f} J; kinetic at the end {out['kinetic']:.4f} J,"
                 f" {out['halves'] / max(out['kinetic'], 1e-30):.0%} of it the halves' translation, moving apart at"
                 f" {out['apart']:.2f} m/s")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("case", nargs="?", default="", help='brazilian parameters "key=value ..." ("" = the defaults)')
    ap.add_argument("--row", type=float, default=0.0, help="the row's distance from the centre along the diameter, / R")
    ap.add_argument("--component", choices=("xx", "yy"), default="xx")
    ap.add_argument("--from", dest="t0", type=float, default=0.0, help="first record printed [us]")
    ap.add_argument("--to", dest="t1", type=float, default=0.0, help="last record printed [us] (0: none)")
    ap.add_argument("--half-width", type=float, default=8.0, help="the row's particles within this many dx of the diameter")
    ap.add_argument("--every", type=int, default=2, help="print every N-th record in the window")
    ap.add_argument("--smoke", action="store_true", help=f"{SMOKE_CASE}, records from 0 to 20 us")
    a = ap.parse_args(argv)
    if a.smoke:
        a.case, a.t0, a.t1, a.half_width, a.every = SMOKE_CASE, 0.0, 20.0, 3.0, 5
    print(report(run(a.case, a.row, a.component, a.t0, a.t1, a.half_width, a.every), a.component))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
