"""`gpdwarp bench`: the report's figures are all there, memory is counted in full, and a rerun
with --markdown keeps the hand-written part of the file. Speeds are printed, never asserted."""

import json
import subprocess
import sys

import pytest

from gpdwarp.studies.bench import HAND_WRITTEN_MARKER

KERNELS = ("neighbour_build", "correction_matrices", "deformation_and_stress_with_damage_check",
           "stress_divergence_hourglass_viscosity", "particle_contact", "integration", "fracture_step",
           "elastic_step", "floor_pair_pass", "phasefield_law_step", "fault_law_step")


def test_bench_reports_every_kernel_and_keeps_hand_written_notes(tmp_path):
    md, js = tmp_path / "benchmarks.md", tmp_path / "bench.json"
    md.write_text(f"# old table\n\n{HAND_WRITTEN_MARKER}\n## Notes\nmeasured by hand\n")
    for _ in range(2):
        subprocess.run([sys.executable, "-m", "gpdwarp", "bench", "--size", "7.5k", "--repeat", "1",
                        "--markdown", str(md), "--json", str(js)], check=True, capture_output=True)
    text = md.read_text()
    assert "old table" not in text and text.count(HAND_WRITTEN_MARKER) == 1
    assert text.rstrip().endswith("measured by hand") and "| goal | this run |" in text
    (r,) = json.loads(js.read_text())["results"]
    assert r["particles"] == 7500 and 40 < r["neighbours_per_particle"] < 56
    for k in KERNELS:
        assert r["seconds"][k] > 0.0, k
    # bytes/particle counts every array: at least the pair lists (index 4 B, gradient 12 B, cut
    # flag 1 B per pair) and two states of displacement, velocity, force, F and stress (2 x 108 B)
    floor = r["pairs"] * 17 / r["particles"] + 2 * 108
    assert floor < r["bytes_per_particle"] < 3 * floor
    # the fault law's crack state on top, per particle (kernels/fault.py Cracks): normals, slips and
    # second-crack vectors (5 vec3, 60 B), the last strain (mat33, 36 B), damage, open flags, friction work,
    # stage, its time and damage, the second crack's open flag, the release and overtaken flags and the energy
    # before a re-forming (10 x 4 B), the continuum's forces around a re-forming (vec3, 12 B, FaultLaw.end_step),
    # the crack band's strength and largest crack-normal tension (2 x 4 B), the re-form offset and the strain
    # before a re-form (2 mat33, 72 B); less the particle law's energy before a re-forming (4 B): 224 B
    extra = r["fault_law_bytes_per_particle"] - r["bytes_per_particle"]
    assert extra == pytest.approx(224.0, abs=1.0)
    print(f"7.5k: fault-law step {r['fault_law_over_particle_law_step']:.2f} x the particle law's, +{extra:.0f} B/particle")
    print(f"7.5k: {r['fracture_particle_steps_per_second'] / 1e6:.2f} M particle-steps/s, "
          f"{r['bytes_per_particle']:.0f} B/particle (floor of the count {floor:.0f})")


def _report(device, name, rate_1m=None):
    def result(size, particles, rate):
        return {"size": size, "particles": particles, "device": device, "bytes_per_particle": 1400.0,
                "fracture_particle_steps_per_second": rate, "fracture_step_over_two_floor_passes": 10.0,
                "elastic_over_fracture_step": 0.8, "seconds": {"fracture_step": particles / rate}}
    results = [result("60k", 60000, 3.0e5)]
    if rate_1m is not None:
        results.append(result("1M", 937500, rate_1m))
    return {"machine": {"device": device, "device_name": name}, "results": results}


def test_goals_table_judges_a_gpu_run_on_the_gpu_goal_only():
    from gpdwarp.studies.bench import GPU_GOAL, goals_table

    def row(table):
        (line,) = [x for x in table.splitlines() if x.startswith(f"| {GPU_GOAL}")]
        return line

    # the goal: at least 2.5e8 particle-steps/s at 1M particles on an H100 or H200
    assert row(goals_table(_report("cuda:0", "NVIDIA H100 80GB HBM3", 3.0e8))).endswith("| met |")
    assert row(goals_table(_report("cuda:0", "NVIDIA H100 80GB HBM3", 1.0e8))).endswith("| not met |")
    assert row(goals_table(_report("cuda:0", "NVIDIA A100-SXM4-40GB", 3.0e8))).endswith("| not met |")
    assert "not measured" in row(goals_table(_report("cuda:0", "NVIDIA H200", None)))
    gpu = goals_table(_report("cuda:0", "NVIDIA H200", 3.0e8))
    assert "60k" not in gpu  # the CPU goals are for the 2-core machine, not judged on a GPU run
    cpu = goals_table(_report("cpu", "CPU"))
    assert "not measured" in row(cpu) and "fracture step at 60k" in cpu
