"""Kernel micro-benchmarks of the GPD step on the UCS specimen (`gpdwarp bench`).

Times each kernel of a step, the whole fracture step (damage check and particle contact
active, as after the first failure) and the elastic-only step, a floor (the cheapest pass
over every neighbour pair), and the NumPy reference of the elastic step. Prints ns per
neighbour pair, particle-steps per second, bytes per particle and peak memory. The timings
the goals are judged on are taken in rounds interleaved over the sizes (run_bench).
"""

from __future__ import annotations

import json
import platform
import resource
import time

import numpy as np
import warp as wp

from gpdwarp.kernels import contact as contact_kernels
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import damage as damage_kernels
from gpdwarp.kernels import floor as floor_kernels
from gpdwarp.kernels import forces as force_kernels
from gpdwarp.kernels import integrate as integrate_kernels
from gpdwarp.kernels import neighbours as neighbour_kernels
from gpdwarp.kernels import stress as stress_kernels
from gpdwarp.kernels.launch import launch_split
from gpdwarp.core.laws import DAMAGE_LAWS, law_class

# the law every other law's step is timed against, and whose kernels the breakdown times: the particle law (the
# default until 2026-12-23; the default's own step, the fault law's, is `fault_law_over_particle_law_step`)
REFERENCE_LAW = "particle"
from gpdwarp.core.solver import GPDSolver

# UCS specimen spacing for each size; "1M" is the lattice nearest a million particles that the
# 60 x 50 x 20 mm prism allows (dx = 0.4 mm: 937 500 particles), for the GPU goal
SIZES = {"7.5k": 2.0e-3, "60k": 1.0e-3, "480k": 0.5e-3, "1M": 0.4e-3}
CPU_SIZES = ("7.5k", "60k", "480k")
GPU_SIZES = ("7.5k", "60k", "480k", "1M")


def _timeit(fn, device, repeat: int) -> float:
    """Best-of-3 mean seconds per call over `repeat` calls."""
    fn()
    wp.synchronize_device(device)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        wp.synchronize_device(device)
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def hash_grid_bytes(grid, points: int) -> int:
    """Memory of a built wp.HashGrid (warp/native/hashgrid.cpp): cell_starts and cell_ends, one
    int each per cell, and point_cells and point_ids, 2 x 1.5 ints each per point reserved."""
    cells = grid._dim_x * grid._dim_y * grid._dim_z
    return 2 * 4 * cells + 2 * 4 * 2 * (points * 3 // 2)


def array_bytes(*objs, points: int = 0) -> int:
    """Bytes of every wp.array and wp.HashGrid held as an attribute of `objs` (each counted once)."""
    seen, total = set(), 0
    for obj in objs:
        for value in vars(obj).values():
            if id(value) in seen:
                continue
            if isinstance(value, wp.array):
                seen.add(id(value))
                total += value.capacity
            elif isinstance(value, wp.HashGrid):
                seen.add(id(value))
                total += hash_grid_bytes(value, points)
    return total


ROUNDS = 3  # interleaved rounds of the goal timings (see run_bench)
BENCH_STRAIN = (2.0e-4, -1.0e-3, 2.0e-4)  # uniform strain of the benchmarked state (x, y = load axis, z)


# the placed copy of each size (timed beside it: placement must cost nothing per step)
BENCH_PLACEMENT = {"origin_x": 5.0, "origin_y": -3.0, "origin_z": 7.0, "load_axis": "z"}


def apply_bench_strain(model, state, placement=None) -> np.ndarray:
    """Give `state` the benchmark's uniform strain (u = BENCH_STRAIN * X in the scene's native
    frame, turned with its `placement`); returns X [m], float64."""
    X = model.reference_positions_host.astype(np.float64)
    if placement is None:
        u = X * np.array(BENCH_STRAIN)
    else:
        u = placement.points(placement.native_points(X) * np.array(BENCH_STRAIN)) - np.asarray(placement.origin)
    state.particle_displacement.assign(u.astype(np.float32))
    return X


class SizeBench:
    """One size of the benchmark: its model and solvers, the per-kernel timings (taken at setup),
    and the three timings the goals are judged on (the fracture step, the elastic step and the
    floor pass), taken in rounds by `time_round` so that run_bench can interleave them with the
    other sizes'."""

    def __init__(self, label: str, dx: float, device, threads: int, repeat: int, numpy_reference: bool):
        from gpdwarp.scenarios.ucs import UCS

        self.label, self.dx, self.device, self.threads, self.repeat = label, dx, device, threads, repeat
        scene = UCS({"dx": dx})
        model, _ = scene.build(device)
        self.model = model
        # the fracture step is the reference law's (REFERENCE_LAW)
        fracture = GPDSolver(model, damage=True, damage_law=REFERENCE_LAW, threads=threads)
        elastic = GPDSolver(model, damage=False, threads=threads)
        a, b = model.state(), model.state()
        self.fracture, self.elastic, self.a, self.b = fracture, elastic, a, b
        dt = fracture.stable_time_step()
        # a realistic strain state, then contact switched on as after the first failure
        X = apply_bench_strain(model, a)
        fracture.update_forces(a)
        fracture.contact_active = True
        # every other law that checks failure, in its own representative damaged state
        # (DamageLaw.prepare_benchmark: the fault law's cracks on 10% of the particles, ...)
        self.laws = {}
        for name in [n for n in DAMAGE_LAWS if n != REFERENCE_LAW and law_class(n).checks_failure]:
            solver = GPDSolver(model, damage=True, damage_law=name, threads=threads)
            la, lb = model.state(), model.state()
            apply_bench_strain(model, la)
            solver.law.prepare_benchmark(solver, la)
            solver.update_forces(la)
            solver.contact_active = True
            self.laws[name] = (solver, la, lb)
        # the same scene placed elsewhere and turned (BENCH_PLACEMENT), timed in the same rounds
        from gpdwarp.run.scene import placement_of

        placed_scene = UCS({"dx": dx, **BENCH_PLACEMENT})
        placed_model, _ = placed_scene.build(device)
        placed = GPDSolver(placed_model, damage=True, damage_law=REFERENCE_LAW, threads=threads)
        qa, qb = placed_model.state(), placed_model.state()
        apply_bench_strain(placed_model, qa, placement_of(placed_scene.p, "y"))
        placed.update_forces(qa)
        placed.contact_active = True
        # the same scene between split Hopkinson bars (the bar ends' update each step)
        bar_scene = UCS({"dx": dx, "loading": "shpb"})
        bar_model, _ = bar_scene.build(device)
        barred = GPDSolver(bar_model, damage=True, damage_law=REFERENCE_LAW, threads=threads)
        ba, bb = bar_model.state(), bar_model.state()
        apply_bench_strain(bar_model, ba)
        barred.update_forces(ba)
        barred.contact_active = True
        # the NSCB at the same spacing, on rigid pins and between bars (pins fixed to the transmitted bar)
        from gpdwarp.scenarios.nscb import NSCB

        nscb = {}
        for loading in ("platen", "shpb"):
            nscb_model, _ = NSCB({"dx": dx, "loading": loading}).build(device)
            solver = GPDSolver(nscb_model, damage=True, damage_law=REFERENCE_LAW, threads=threads)
            na, nb = nscb_model.state(), nscb_model.state()
            apply_bench_strain(nscb_model, na)
            solver.update_forces(na)
            solver.contact_active = True
            nscb[loading] = (solver, na, nb)
        t_new = a.time + dt
        times = {}
        times["neighbour_build"] = _timeit(
            lambda: neighbour_kernels.build_neighbour_list(model.particle_reference_position, model.support_radius, device),
            device, max(1, repeat // 10))

        def all_corrections():
            fracture.particle_dirty.fill_(1)
            correction_kernels.launch_correction(model, fracture)

        times["correction_matrices"] = _timeit(all_corrections, device, repeat)
        # the reference law's own kernels (the particle law's, kernels/damage.py)
        times["interaction_factor"] = _timeit(
            lambda: damage_kernels.launch_interaction_factor(model, fracture, fracture.law, a, t_new), device, repeat)
        times["deformation_and_stress_with_damage_check"] = _timeit(
            lambda: damage_kernels.launch_stress(model, fracture, fracture.law, a, b, t_new, dt), device, repeat)
        times["deformation_and_stress_elastic"] = _timeit(
            lambda: stress_kernels.launch_elastic_stress(model, elastic, b), device, repeat)
        times["stress_divergence_hourglass_viscosity"] = _timeit(
            lambda: force_kernels.launch_forces(model, fracture, b, b.particle_force), device, repeat)
        times["plane_contact"] = _timeit(lambda: contact_kernels.launch_plane_contact(model, b, t_new, dt), device, repeat)
        times["particle_contact"] = _timeit(lambda: contact_kernels.launch_particle_contact(model, fracture, b), device, repeat)
        times["integration"] = _timeit(lambda: (integrate_kernels.launch_kick_drift(model, a, b, dt),
                                                integrate_kernels.launch_kick(model, fracture, a, b, dt)), device, repeat)
        self.times = times
        values = wp.array(X.astype(np.float32), dtype=wp.vec3, device=device)
        out = wp.zeros_like(values)
        self.goal_timings = {
            "fracture_step": lambda: fracture.step(a, b, dt),
            "placed_fracture_step": lambda: placed.step(qa, qb, dt),
            "shpb_fracture_step": lambda: barred.step(ba, bb, dt),
            "nscb_fracture_step": lambda: nscb["platen"][0].step(nscb["platen"][1], nscb["platen"][2], dt),
            "nscb_shpb_fracture_step": lambda: nscb["shpb"][0].step(nscb["shpb"][1], nscb["shpb"][2], dt),
            **{f"{name}_law_step": (lambda s=s, la=la, lb=lb: s.step(la, lb, dt))
               for name, (s, la, lb) in self.laws.items()},
            "elastic_step": lambda: elastic.step(a, b, dt),
            "floor_pair_pass": lambda: launch_split(
                floor_kernels.pair_pass_floor, model, threads, [model.neighbour_offsets, model.neighbour_indices, values],
                [out]),
        }
        for fn in self.goal_timings.values():
            fn()  # first call outside the timing
        self.rounds = {k: [] for k in self.goal_timings}
        self.numpy_seconds = None
        self._numpy_step = None
        if numpy_reference:
            from gpdwarp.studies.reference_numpy import NumpyElasticStep

            ref = NumpyElasticStep(model, fracture.hourglass_alpha)
            u = a.particle_displacement.numpy().astype(np.float64)
            self._numpy_step = lambda: ref.forces(u)

    def time_round(self) -> None:
        """One round of the goal timings: each the mean of `repeat` calls, one after the other
        (and the NumPy reference's single call, which takes seconds)."""
        for k, fn in self.goal_timings.items():
            wp.synchronize_device(self.device)
            t0 = time.perf_counter()
            for _ in range(self.repeat):
                fn()
            wp.synchronize_device(self.device)
            self.rounds[k].append((time.perf_counter() - t0) / self.repeat)
        if self._numpy_step is not None:
            t0 = time.perf_counter()
            self._numpy_step()
            t = time.perf_counter() - t0
            self.numpy_seconds = t if self.numpy_seconds is None else min(self.numpy_seconds, t)

    def result(self) -> dict:
        model, n, pairs = self.model, self.model.particle_count, self.model.pair_count
        times = dict(self.times)
        for k, values in self.rounds.items():
            times[k] = min(values)
        result = {
            "size": self.label, "dx": self.dx, "particles": n, "pairs": pairs, "neighbours_per_particle": pairs / n,
            "device": str(self.device), "threads": self.threads if not self.device.is_cuda else None,
            "seconds": times,
            "rounds_seconds": {k: list(v) for k, v in self.rounds.items()},
            "ns_per_pair": {k: v / pairs * 1e9 for k, v in times.items()},
            "fracture_particle_steps_per_second": n / times["fracture_step"],
            "elastic_particle_steps_per_second": n / times["elastic_step"],
            "fracture_step_over_two_floor_passes": times["fracture_step"] / (2.0 * times["floor_pair_pass"]),
            "elastic_over_fracture_step": times["elastic_step"] / times["fracture_step"],
            **{f"{name}_law_over_{REFERENCE_LAW}_law_step": times[f"{name}_law_step"] / times["fracture_step"]
               for name in self.laws},
            "placed_over_origin_step": times["placed_fracture_step"] / times["fracture_step"],
            "shpb_over_platen_step": times["shpb_fracture_step"] / times["fracture_step"],
            "nscb_shpb_over_platen_step": times["nscb_shpb_fracture_step"] / times["nscb_fracture_step"],
            "bytes_per_particle": array_bytes(model, self.a, self.b, self.fracture, self.fracture.law, points=n) / n,
            **{f"{name}_law_bytes_per_particle": array_bytes(model, la, lb, s, s.law, points=n) / n
               for name, (s, la, lb) in self.laws.items()},
        }
        if self.numpy_seconds is not None:
            result["numpy_elastic_step_seconds"] = self.numpy_seconds
            result["speedup_over_numpy"] = self.numpy_seconds / times["elastic_step"]
        return result


def default_sizes(device) -> tuple[str, ...]:
    return GPU_SIZES if wp.get_device(device).is_cuda else CPU_SIZES


def run_bench(device="cpu", sizes=None, threads=None, repeat=None, numpy_reference=True) -> dict:
    from gpdwarp.core.solver import default_threads

    device = wp.get_device(device)
    sizes = sizes or default_sizes(device)
    threads = threads or default_threads()
    benches = []
    for label in sizes:
        if device.is_cuda:
            reps = repeat or 20  # a step takes milliseconds there even at 1M particles
        else:
            reps = repeat or {"7.5k": 50, "60k": 10, "480k": 3}.get(label, 2)
        with wp.ScopedDevice(device):
            # the NumPy reference is a CPU code: timed at the two small sizes only (3 s a step at 60k)
            benches.append(SizeBench(label, SIZES[label], device, threads, reps,
                                     numpy_reference and label in ("7.5k", "60k")))
    # The goals are judged on ratios of timings: step / floor and elastic / fracture within a
    # size, the cost per particle-step between sizes. This machine's speed drifts by up to 2x
    # within minutes, so those timings are taken in rounds, every size and every quantity once
    # per round, and each keeps its best round: what a ratio compares was measured in the same
    # minutes.
    for _ in range(ROUNDS):
        for bench in benches:
            with wp.ScopedDevice(device):
                bench.time_round()
    results = [bench.result() for bench in benches]
    return {
        "machine": {"platform": platform.platform(), "processor": platform.processor(), "cpu": _cpu_name(),
                    "device": str(device), "device_name": device.name, "warp": wp.__version__},
        "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
        "results": results,
    }


def _cpu_name() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def format_report(report: dict) -> str:
    lines = [f"gpdwarp bench on {report['machine']['device']} ({report['machine']['device_name']}; "
             f"{report['machine']['cpu']}), warp {report['machine']['warp']}", ""]
    keys = list(report["results"][0]["seconds"])
    head = "| kernel | " + " | ".join(f"{r['size']} ({r['particles']} p, {r['neighbours_per_particle']:.1f} nb): ms / ns per pair"
                                        for r in report["results"]) + " |"
    lines += [head, "|---|" + "---|" * len(report["results"])]
    for k in keys:
        lines.append(f"| {k} | " + " | ".join(f"{r['seconds'][k] * 1e3:.2f} / {r['ns_per_pair'][k]:.2f}" for r in report["results"]) + " |")
    lines.append("")
    for r in report["results"]:
        text = (f"{r['size']}: fracture step {r['fracture_particle_steps_per_second'] / 1e6:.2f} M particle-steps/s, "
                f"elastic {r['elastic_particle_steps_per_second'] / 1e6:.2f} M; fracture step = "
                f"{r['fracture_step_over_two_floor_passes']:.2f} x two floor passes; elastic/fracture = "
                f"{r['elastic_over_fracture_step']:.2f}; {r['bytes_per_particle']:.0f} bytes/particle; "
                + "".join(f"{name}-law step {r[f'{name}_law_over_{REFERENCE_LAW}_law_step']:.2f} x the "
                          f"{REFERENCE_LAW} law's ({r[f'{name}_law_bytes_per_particle']:.0f} bytes/particle); "
                          for name in _bench_laws(r)) +
                f"placed at (5, -3, 7) m and turned onto z "
                f"{r['placed_over_origin_step']:.2f} x at the origin; between SHPB bars "
                f"{r['shpb_over_platen_step']:.2f} x between platens")
        if "speedup_over_numpy" in r:
            text += f"; NumPy reference {r['numpy_elastic_step_seconds'] * 1e3:.0f} ms/step, speed-up {r['speedup_over_numpy']:.1f}x"
        lines.append(text)
    for r in report["results"]:
        if "rounds_seconds" in r:
            spread = "; ".join(f"{k} " + " / ".join(f"{t * 1e3:.2f}" for t in v) for k, v in r["rounds_seconds"].items())
            lines.append(f"{r['size']} rounds (ms, the best one counts): {spread}")
    per = [r["seconds"]["fracture_step"] / r["particles"] for r in report["results"]]
    if len(per) > 1:
        lines.append(f"cost per particle-step at {report['results'][-1]['size']} / at {report['results'][0]['size']}: {per[-1] / per[0]:.2f}")
    lines.append(f"peak RSS {report['peak_rss_bytes'] / 2**20:.0f} MiB")
    return "\n".join(lines)


# the step of a law against the reference law's (REFERENCE_LAW), at 60k: the goals the issues that built them set (the speed
# issue "Faults that slide"'s for the fault law, at most 1.5x the particle law's)
LAW_STEP_GOALS = {"fault": 1.5}


def _bench_laws(result: dict) -> list[str]:
    """The laws whose steps a result timed besides the reference law's, in the registry's order."""
    return [name for name in DAMAGE_LAWS if f"{name}_law_step" in result["seconds"]]


GOALS = "Goals of the speed issue, on a 2-core machine (CPU figures), and whether this run meets them"
GPU_GOALS = "The speed issue's GPU goal, and whether this run meets it"
GPU_GOAL = ">= 2.5e8 particle-steps/s at 1M particles on an H100/H200"


def goals_table(report: dict) -> str:
    by = {r["size"]: r for r in report["results"]}
    rows = []

    def add(goal, value, ok):
        rows.append(f"| {goal} | {value} | {'met' if ok else 'not met'} |")

    if str(report["machine"]["device"]).startswith("cuda"):
        # the CPU goals are for the 2-core machine; a GPU run is judged on the GPU goal alone
        name = report["machine"]["device_name"]
        if "1M" in by:
            r = by["1M"]
            rate = r["fracture_particle_steps_per_second"]
            card = any(k in name for k in ("H100", "H200"))
            add(GPU_GOAL, f"{rate:.3g} (fracture step, {r['particles']} particles, {name})", rate >= 2.5e8 and card)
        else:
            add(GPU_GOAL, "not measured: run with --size 1M", False)
        return "\n".join([f"## {GPU_GOALS}", "", "| goal | this run | |", "|---|---|---|", *rows, ""])
    if "60k" in by:
        r = by["60k"]
        add("fracture step at 60k >= 2.5 M particle-steps/s", f"{r['fracture_particle_steps_per_second'] / 1e6:.2f} M",
            r["fracture_particle_steps_per_second"] >= 2.5e6)
        add("fracture step at 60k <= 3x two floor passes", f"{r['fracture_step_over_two_floor_passes']:.2f}x",
            r["fracture_step_over_two_floor_passes"] <= 3.0)
        if "speedup_over_numpy" in r:
            add(">= 10x the NumPy reference (60k)", f"{r['speedup_over_numpy']:.1f}x", r["speedup_over_numpy"] >= 10.0)
        add("elastic step <= 0.7x fracture step (60k)", f"{r['elastic_over_fracture_step']:.2f}", r["elastic_over_fracture_step"] <= 0.7)
        for name, limit in LAW_STEP_GOALS.items():
            key = f"{name}_law_over_{REFERENCE_LAW}_law_step"
            if key in r:
                add(f"{name}-law fracture step <= {limit}x the {REFERENCE_LAW} law's (60k, in its benchmarked "
                    "damaged state)", f"{r[key]:.2f}x", r[key] <= limit)
    if "7.5k" in by and "480k" in by:
        ratio = (by["480k"]["seconds"]["fracture_step"] / by["480k"]["particles"]) / (
            by["7.5k"]["seconds"]["fracture_step"] / by["7.5k"]["particles"])
        add("cost per particle-step at 480k <= 1.3x that at 7.5k", f"{ratio:.2f}x", ratio <= 1.3)
    worst = max(r["bytes_per_particle"] for r in report["results"])
    add("<= 1.5 KB per particle, neighbour lists included", f"{worst:.0f} B", worst <= 1536)
    add(GPU_GOAL, "not measured here: a CPU run (`gpdwarp bench --device cuda:0` measures it)", False)
    return "\n".join([f"## {GOALS}", "", "| goal | this run | |", "|---|---|---|", *rows, ""])


# In a --markdown file, everything from this line on is kept when the benchmark rewrites the file.
HAND_WRITTEN_MARKER = "<!-- hand-written below: kept when gpdwarp bench --markdown rewrites the part above -->"


GPU_REPORT = "benchmarks-gpu.md"


def markdown_report(report: dict, command: str, previous: str | None = None, gpu_report_exists: bool = False) -> str:
    """The report as markdown; `previous` (the file's former text) gives the hand-written part to keep;
    `gpu_report_exists`: whether a GPU run's report (GPU_REPORT) lies beside the file (CPU runs)."""
    kept = ""
    if previous and HAND_WRITTEN_MARKER in previous:
        kept = previous[previous.index(HAND_WRITTEN_MARKER):]
    on_gpu = report["results"][0]["device"].startswith("cuda")
    how = f"`gpdwarp bench --device cuda:0 --markdown docs/{GPU_REPORT}` measures them, with the card, at 7.5k to 1M particles."
    if on_gpu:
        gpu_note = ""
    elif gpu_report_exists:
        gpu_note = f"GPU figures: [{GPU_REPORT}]({GPU_REPORT}). {how}"
    else:
        gpu_note = f"GPU figures are still to be measured: no CUDA device has run this benchmark yet. {how}"
    return "\n".join([
        "# Benchmarks", "",
        f"Produced by `{command}`; the machine: {report['machine']['cpu']}, {report['machine']['platform']}, "
        f"warp {report['machine']['warp']}, device {report['machine']['device']}. Times are the best of three "
        "means; the fracture step, the elastic step and the floor pass (the goals' timings) are taken in three "
        "rounds interleaved over all sizes, so that the ratios compare timings of the same minutes. ns per pair "
        "divide by the neighbour pairs of the model. The fracture step (the particle law, the default) has the "
        "damage check and particle contact on (as after the first failure); each other law's step has them too, in its "
        "benchmarked damaged state (DamageLaw.prepare_benchmark): the pair-law step a crack "
        "facet on 10% of the particles, whose pairs (about 30% of all) are cut and half softened; the phase-field "
        "step its three Jacobi sweeps; the elastic step neither.", "",
        "```", format_report(report), "```", "",
        goals_table(report),
        gpu_note, "", kept])
