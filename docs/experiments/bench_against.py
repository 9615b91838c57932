"""Time the step of this tree against an earlier commit's, interleaved on the same machine (docs/benchmarks.md).

Checks the commit out into a temporary git worktree and runs `gpdwarp bench` from it and from this
tree, alternately, `--pairs` times, with the venv's packages (the earlier tree is imported through a
meta-path finder that maps gpdwarp, gpdwarp.kernels, gpdwarp.render and gpdwarp.scenarios to the
worktree). Prints each run's best-round step times [ms] per size: the fracture step (the default law),
the elastic step and each other law's step that both trees time.

    python docs/experiments/bench_against.py dd699ad --size 7.5k --size 60k --pairs 2    # ~50 minutes
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FINDER = '''
import importlib.abc, importlib.util, sys
from importlib.machinery import PathFinder
MAPPING = {"gpdwarp": "{root}/gpdwarp", "gpdwarp.kernels": "{root}/kernels", "gpdwarp.render": "{root}/render",
           "gpdwarp.scenarios": "{root}/scenarios"}
class Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name in MAPPING:
            return importlib.util.spec_from_file_location(name, MAPPING[name] + "/__init__.py",
                                                          submodule_search_locations=[MAPPING[name]])
        parent = name.rpartition(".")[0]
        if parent in MAPPING:
            return PathFinder.find_spec(name, path=[MAPPING[parent]])
        return None
sys.meta_path.insert(0, Finder())
import gpdwarp
assert gpdwarp.__file__.startswith("{root}/"), gpdwarp.__file__
from gpdwarp.cli import main
sys.exit(main(sys.argv[1:]))
'''


def bench(command: list[str], json_path: Path) -> dict:
    subprocess.run(command + ["--json", str(json_path)], check=True, capture_output=True, cwd=tempfile.gettempdir())
    return json.loads(json_path.read_text())


def steps(report: dict) -> dict:
    out = {}
    for r in report["results"]:
        s = r["seconds"]
        out[r["size"]] = {k: v * 1e3 for k, v in s.items() if k.endswith("_step")}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("commit")
    ap.add_argument("--size", action="append", default=None)
    ap.add_argument("--pairs", type=int, default=2)
    args = ap.parse_args(argv)
    sizes = sum((["--size", s] for s in (args.size or ["7.5k", "60k"])), [])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        worktree = tmp / "old"
        subprocess.run(["git", "worktree", "add", "--detach", str(worktree), args.commit], check=True, cwd=ROOT,
                       capture_output=True)
        try:
            launcher = tmp / "old_gpdwarp.py"
            launcher.write_text(FINDER.replace("{root}", str(worktree)))
            runs = {"this tree": [sys.executable, "-m", "gpdwarp", "bench", *sizes],
                    args.commit: [sys.executable, str(launcher), "bench", *sizes]}
            results = {name: [] for name in runs}
            for k in range(args.pairs):
                for name, command in runs.items():
                    results[name].append(steps(bench(command, tmp / f"{k}-{len(results[name])}.json")))
                    print(f"pair {k + 1}: {name} done", file=sys.stderr, flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(worktree)], cwd=ROOT, capture_output=True)
    for size in results["this tree"][0]:
        keys = [k for k in results["this tree"][0][size] if all(k in r[size] for rs in results.values() for r in rs)]
        print(f"\n{size}: best-round step times [ms], one column per bench run")
        print("| step | " + " | ".join(f"{name} #{k + 1}" for name in results for k in range(args.pairs)) + " |")
        print("|---|" + "---|" * (len(results) * args.pairs))
        for key in keys:
            print(f"| {key} | " + " | ".join(f"{r[size][key]:.1f}" for name in results for r in results[name]) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
