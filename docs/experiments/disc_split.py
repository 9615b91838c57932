"""Does a Brazilian disc split in tension, and where does the energy go? (issue "Tensile cracks that split the disc")

Each case is `key=value ...` of the brazilian scene's parameters (the rock's constants and the law's options are
among them: fracture_toughness, release, release_time, ...); the run is the scene with them. Printed per case:
sigma_t over the 3D criterion's centre strength, the first 1% and 5% of the failures (the tensile share, their
median distance from the loaded diameter x / R and from the centre along it y / R), the damage at the peak and
at the end (and its share within 0.2 R of the diameter), the pieces that came apart at the end (separated, of at
least 1% of the disc), the damage energy the ledger booked against G_I x the diameter's area D t (what a clean
split dissipates), the largest kinetic energy after the peak against the strain energy at the peak, and the wall
time.

    python docs/experiments/disc_split.py "" "dx=1.25e-3"                      # the scene's defaults, and finer
    python docs/experiments/disc_split.py "omega=1000" "omega=1000 release=linear" --workers 2
    python docs/experiments/disc_split.py "diameter=0.2 thickness=0.025 dx=5e-3 speed=1.2"
    python docs/experiments/disc_split.py "" --timeline      # and when each kind of failure began, by x / R
    python docs/experiments/disc_split.py "" --bridges       # and where the fragment graph still joins the halves
    python docs/experiments/disc_split.py "omega=1000 thickness=0.02" --machine hold --drop 0.8
    python docs/experiments/disc_split.py --smoke                              # dx 5 mm, a few seconds

--timeline adds, per case, the onset times of three kinds of failure (tensile cracks complete at the end,
tensile cracks that began to soften and stopped, shear cracks), in bands of the distance from the loaded
diameter: their count, onset-time quartiles and median y / R (the distance from the centre along the diameter).

--machine hold|retract stands for a testing machine's break detection (flat platens only): once the load has fallen
below --drop of its peak, the platens stop where they are (hold) or go back at the speed they came (retract), and
the run goes on as the scene's does. Printed per case: when that happened, at what load and share failed, and the
share failed and the load 10, 20 and 40 us later.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

SMOKE_CASE = "dx=0.005 speed=3"
# the shares of the failures, in the order they failed, that the table describes
FIRST_SHARES = (0.01, 0.05)
# --bridges: the diametral crack is through between the platens' contacts once the fragment graph keeps no pair
# across the loaded diameter within this distance of the centre (|y| / R; a flat contact's half-width is about 0.15 R)
TRACK_THROUGH = 0.8


def run_case(case: str, threads: int, track: bool = False, machine: tuple | None = None) -> dict:
    os.environ["GPDWARP_THREADS"] = str(threads)
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = getattr(wp, "LOG_WARNING", 30)
    import numpy as np

    import gpdwarp  # noqa: F401
    from gpdwarp.core.params import parse_assignments
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.brazilian import Brazilian

    scene = Brazilian(parse_assignments(case.split()))
    bridges = []  # per record: time, damaged fraction, load, kept pairs across the diameter, their least |y| / R
    if track:
        original = scene.measure

        def measure_and_track(model, host, t):
            row = original(model, host, t)
            if not bridges:
                from gpdwarp.parts.fragments import _each_pair_once
                from gpdwarp.run.scene import placement_of

                i, j, k = _each_pair_once(model)
                native = placement_of(scene.p, "y").native_points(model.reference_positions_host)
                cross = native[i, 0] * native[j, 0] < 0.0
                mid_y = np.abs(0.5 * (native[i, 1] + native[j, 1])) / (0.5 * scene.p["diameter"])
                bridges.append((k[cross], mid_y[cross]))
            index, mid_y = bridges[0]
            kept = scene.fracture.pair_state(host)[0][index] < 1.0
            bridges.append((t, row["damaged_fraction"], row["load"], int(kept.sum()),
                            float(mid_y[kept].min()) if kept.any() else 1.0))
            return row

        scene.measure = measure_and_track
    acted = []  # --machine: (time, load over the peak, damaged fraction) when it acted, then every record after
    if machine is not None:
        mode, drop = machine
        if scene.p["loading"] != "platens":
            raise ValueError(f"--machine is accepted with loading = platens only, not {scene.p['loading']}")
        measured = scene.measure
        peak = [0.0]

        def measure_and_stop(model, host, t):
            row = measured(model, host, t)
            peak[0] = max(peak[0], row["load"])
            if not acted and row["damaged_fraction"] > 0.0 and row["load"] < drop * peak[0]:
                # the platens' travel so far (the scene's ramp; kernels/contact.py ramped_travel) folded into their
                # points: hold keeps them there, retract runs them back at the speed they came
                ramp = scene.p["ramp_time"]
                travel = t - 0.5 * ramp if t > ramp else 0.5 * t * t / ramp
                velocity = model.plane_velocity.numpy().astype(np.float64)
                folds = 1.0 if mode == "hold" else 2.0
                model.plane_point.assign((model.plane_point.numpy() + folds * travel * velocity).astype(np.float32))
                model.plane_velocity.assign((0.0 if mode == "hold" else -1.0) * velocity.astype(np.float32))
            if acted or (row["load"] < drop * peak[0] and row["damaged_fraction"] > 0.0):
                acted.append((t, row["load"] / peak[0], row["damaged_fraction"]))
            return row

        scene.measure = measure_and_stop
    start = time.perf_counter()
    run = Run(scene, None, quiet=True)
    s = run.execute()
    wall = time.perf_counter() - start
    model, host, p = run.model, scene._host, scene.p
    radius = 0.5 * p["diameter"]
    code, when = host["particle_damage"], host["particle_damage_time"]
    failed = np.flatnonzero(code != 0)
    order = failed[np.argsort(when[failed], kind="stable")]
    x = scene.off_diameter / radius
    along = np.sqrt(np.maximum(scene.radius_from_centre ** 2 - scene.off_diameter ** 2, 0.0)) / radius
    out = {"case": case or "(defaults)", "dx": p["dx"], "diameter": p["diameter"], "particles": model.particle_count,
           "sigma_t": s["tensile_strength"], "over_centre": s.get("tensile_strength_over_centre_strength")}
    for share in FIRST_SHARES:
        first = order[: max(1, int(round(share * model.particle_count)))] if len(order) else order
        out[f"first{share:g}_tensile"] = float(np.mean(code[first] == 1)) if len(first) else None
        out[f"first{share:g}_x"] = float(np.median(x[first])) if len(first) else None
        out[f"first{share:g}_y"] = float(np.median(along[first])) if len(first) else None
    history = run.history
    k = int(np.argmax([r["load"] for r in history]))
    out["damaged_at_peak"] = history[k]["damaged_fraction"]
    after = failed[when[failed] > history[k]["time"]]
    out["after_peak_tensile"] = float(np.mean(code[after] == 1)) if len(after) else None
    out["tensile_all"] = float(np.mean(code[failed] == 1)) if len(failed) else None
    out["damaged_end"] = s["damaged_fraction"]
    out["near_diameter"] = s.get("damage_near_diameter")
    shares = s.get("piece_shares_separated_at_end") or []
    out["pieces"] = shares[:3]
    out["split"] = len(shares) >= 2 and shares[1] >= 0.4
    g_area = model.material.fracture_energy * p["diameter"] * p["thickness"]
    out["damage_energy"] = history[-1]["damage_dissipation"]
    out["damage_over_split"] = out["damage_energy"] / g_area
    out["kinetic_after_peak"] = max(r["kinetic_energy"] for r in history[k:])
    out["strain_at_peak"] = history[k]["strain_energy"]
    out["ledger"] = (s["energy_balance_error_min"], s["energy_balance_error_max"])
    out["wall_s"] = wall
    d = host["fault_damage"] if "fault_damage" in host else np.where(code != 0, 1.0, 0.0)
    kinds = {"tensile, complete": (code == 1) & (d >= 0.95), "tensile, partly softened": (code == 1) & (d < 0.95),
             "shear": code == 2}
    out["timeline"] = []
    for name, sel in kinds.items():
        for lo in np.arange(0.0, 1.0, 0.2):
            band = sel & (x >= lo) & (x < lo + 0.2)
            if band.any():
                q = np.quantile(when[band], [0.25, 0.5, 0.75]) * 1e6
                out["timeline"].append((name, lo, int(band.sum()), q, float(np.median(along[band]))))
    out["peak_time_us"] = history[k]["time"] * 1e6
    if machine is not None:
        out["machine"] = {"mode": machine[0], "drop": machine[1], "records": acted}
    if track:
        rows = bridges[1:]
        peak_load = max(r[2] for r in rows)
        through = next((r for r in rows if r[4] >= TRACK_THROUGH), None)
        out["bridges"] = {"end": rows[-1], "through": through, "peak_load": peak_load}
    return out


def _f(v, fmt):
    return "-" if v is None else format(v, fmt)


def table(rows) -> str:
    lines = ["| case | dx (mm) | sigma_t (MPa) / centre strength | first 1%: tensile, x/R, y/R | first 5%: tensile, "
             "x/R, y/R | damaged at peak / end (near diameter) | tensile: all, after the peak | pieces (separated) | damage energy / G_I D t | "
             "KE after peak / strain energy at peak | ledger | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        firsts = [f"{_f(r[f'first{s:g}_tensile'], '.0%')}, {_f(r[f'first{s:g}_x'], '.2f')}, "
                  f"{_f(r[f'first{s:g}_y'], '.2f')}" for s in FIRST_SHARES]
        lines.append(
            f"| {r['case']} | {r['dx'] * 1e3:g} | {r['sigma_t'] / 1e6:.2f} / {_f(r['over_centre'], '.2f')} | "
            f"{firsts[0]} | {firsts[1]} | {r['damaged_at_peak']:.1%} / {r['damaged_end']:.0%} "
            f"({_f(r['near_diameter'], '.0%')}) | {_f(r['tensile_all'], '.0%')}, {_f(r['after_peak_tensile'], '.0%')} | "
            f"{', '.join(f'{p:.0%}' for p in r['pieces']) or '-'}"
            f"{' split' if r['split'] else ''} | {r['damage_over_split']:.2f} | "
            f"{r['kinetic_after_peak'] / max(r['strain_at_peak'], 1e-30):.2f} | "
            f"{100 * r['ledger'][0]:+.2f}..{100 * r['ledger'][1]:+.2f}% | {r['wall_s']:.0f} |")
    return "\n".join(lines)


def size_effect(rows) -> str:
    """Bazant's size-effect laws fitted (least squares) to sigma_t against D over the cases: type 1, failure at
    crack initiation from a smooth surface, sigma_N = f_inf (1 + D_b / D); type 2, a notched specimen's,
    sigma_N = B / sqrt(1 + D / D_0); their parameters and each case's relative residual."""
    import numpy as np
    from scipy.optimize import curve_fit

    D = np.array([r["diameter"] for r in rows])
    s = np.array([r["sigma_t"] for r in rows])
    laws = {"type 1, f_inf (1 + D_b / D)": (lambda d, f, b: f * (1.0 + b / d), (s.min(), D.min()), ("f_inf", "D_b")),
            "type 2, B / sqrt(1 + D / D_0)": (lambda d, b, d0: b / np.sqrt(1.0 + d / d0), (s.max(), D.max()),
                                              ("B", "D_0"))}
    lines = []
    for name, (law, guess, names) in laws.items():
        p, _ = curve_fit(law, D, s, p0=guess, maxfev=20000)
        scale = (1e-6, 1e3)  # MPa and mm
        shown = ", ".join(f"{n} {v * k:.4g} {'MPa' if k == 1e-6 else 'mm'}" for n, v, k in zip(names, p, scale))
        res = ", ".join(f"{100 * (law(d, *p) / x - 1.0):+.1f}%" for d, x in zip(D, s))
        lines.append(f"size effect, {name}: {shown}; residuals {res}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("cases", nargs="*", help='brazilian parameters "key=value ..." per case ("" = the defaults)')
    ap.add_argument("--workers", type=int, default=1, help="cases at a time, each in its own process")
    ap.add_argument("--smoke", action="store_true", help=f"one case, {SMOKE_CASE}, in this process")
    ap.add_argument("--timeline", action="store_true", help="print when each kind of failure began, by x / R")
    ap.add_argument("--machine", choices=("hold", "retract"), help="the machine's break detection: the platens stop "
                    "(hold) or go back (retract) once the load has fallen below --drop of its peak")
    ap.add_argument("--drop", type=float, default=0.8, help="--machine: the share of the peak load that sets it off")
    ap.add_argument("--bridges", action="store_true", help="print where the fragment graph still joins the halves: the "
                    "pairs across the loaded diameter it keeps, at the end and when none is left within "
                    f"{TRACK_THROUGH:g} R of the centre")
    args = ap.parse_args(argv)
    cases = [SMOKE_CASE] if args.smoke else (args.cases or [""])
    if not 0.0 < args.drop <= 1.0:
        ap.error(f"--drop {args.drop} is not accepted: a share of the peak load in (0, 1]")
    machine = None if args.machine is None else (args.machine, args.drop)
    if args.workers > 1 and len(cases) > 1:
        threads = max(1, (os.cpu_count() or 1) // args.workers)
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(pool.map(run_case, cases, [threads] * len(cases), [args.bridges] * len(cases),
                                 [machine] * len(cases)))
    else:
        rows = [run_case(c, int(os.environ.get("GPDWARP_THREADS", os.cpu_count() or 1)), args.bridges, machine)
                for c in cases]
    print(table(rows))
    for r in rows if machine else []:
        m = r["machine"]
        if not m["records"]:
            print(f"{r['case']}: the load never fell below {m['drop']:g} of its peak")
            continue
        t0, load0, dmg0 = m["records"][0]
        later = []
        for wait in (10e-6, 20e-6, 40e-6):
            after = [x for x in m["records"] if x[0] >= t0 + wait]
            if after:
                later.append(f"+{wait * 1e6:.0f} us: {100 * after[0][2]:.1f}% failed, load {after[0][1]:.2f}")
        print(f"{r['case']}: the platens {m['mode']} at {t0 * 1e6:.1f} us (load {load0:.2f} of its peak, "
              f"{100 * dmg0:.1f}% failed); " + "; ".join(later))
    if len({r["diameter"] for r in rows}) >= 3:
        print("\n" + size_effect(rows))
    if args.bridges:
        for r in rows:
            b = r["bridges"]
            t, dmg, load, n, y = b["end"]
            line = (f"{r['case']}: at the end ({t * 1e6:.1f} us) {n} pairs across the loaded diameter unbroken in the "
                    f"fragment graph, the nearest the centre at |y| = {y:.2f} R; ")
            if b["through"]:
                t, dmg, load, n, y = b["through"]
                line += (f"none within {TRACK_THROUGH:g} R of the centre from {t * 1e6:.1f} us on ({n} left, the nearest "
                         f"at {y:.2f} R; the load {load / b['peak_load']:.2f} of its peak, {dmg:.1%} damaged)")
            else:
                line += f"never none within {TRACK_THROUGH:g} R"
            print(line)
    if args.timeline:
        for r in rows:
            print(f"\n{r['case']}: peak at {r['peak_time_us']:.1f} us\n\n| failure | x / R | count | onset (us): "
                  "quartiles | median y / R |\n|---|---|---|---|---|")
            for name, lo, n, q, y in r["timeline"]:
                print(f"| {name} | {lo:.1f}-{lo + 0.2:.1f} | {n} | {q[0]:.1f} / {q[1]:.1f} / {q[2]:.1f} | {y:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
