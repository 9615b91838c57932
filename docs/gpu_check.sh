#!/bin/sh
# The GPU check of the speed issue (docs/benchmarks.md), in one go, on a machine with a CUDA GPU:
#   1. `gpdwarp bench --device cuda:0` at 7.5k, 60k, 480k and 1M particles, the card named
#      (OUTDIR/benchmarks-gpu.md, the report to commit as docs/benchmarks-gpu.md, and bench-gpu.json);
#   2. the same coarse ucs run (dx 5 mm, 20 m/s, seed 1) on the CPU and on the GPU, and their
#      summaries side by side (float32 sums in another order: equal up to rounding until the first
#      failure, then free to differ as any brittle cascade does);
#   3. the default ucs run at dx 1 mm (60k particles) on the GPU: what a user's run costs there.
#
#   sh docs/gpu_check.sh [OUTDIR]        # default runs/gpu-check; PYTHON=... picks the interpreter
#
# Needs warp-lang with CUDA importable by $PYTHON. Run from the checkout: where gpdwarp itself is
# not installed (a bare GPU machine), the script lays out the package from the checkout in a
# temporary folder (gpdwarp/ with kernels/, scenarios/, render/ as its subpackages, as
# pyproject.toml maps them) and puts that on PYTHONPATH.
set -eu
out=${1:-runs/gpu-check}
py=${PYTHON:-python3}
mkdir -p "$out"
out=$(cd "$out" && pwd)
here=.
if ! "$py" -c "import gpdwarp.kernels" 2>/dev/null; then
    site=$(mktemp -d)
    mkdir "$site/gpdwarp"
    cp -r gpdwarp/. "$site/gpdwarp/"
    for sub in kernels scenarios render; do cp -r "$sub" "$site/gpdwarp/$sub"; done
    export PYTHONPATH="$site${PYTHONPATH:+:$PYTHONPATH}"
    echo "gpdwarp laid out from the checkout in $site"
    here=$site  # run from there: the checkout's own gpdwarp/ (no kernels/ inside) must not shadow it
fi
gpd() { (cd "$here" && "$py" -m gpdwarp "$@"); }
export PYTHONUNBUFFERED=1
(nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv || true) > "$out/gpu.txt" 2>&1
cat "$out/gpu.txt"
echo "== 1. benchmark on cuda:0"
gpd bench --device cuda:0 --json "$out/bench-gpu.json" --markdown "$out/benchmarks-gpu.md"
echo "== 2. the same coarse run on the CPU and on the GPU"
for dev in cpu cuda:0; do
    gpd run ucs --device "$dev" --set dx=0.005 --set speed=20 --set seed=1 \
        --out "$out/ucs-coarse-$(echo "$dev" | tr -d :)" --force --quiet
done
"$py" - "$out" <<'PY'
import json, sys
out = sys.argv[1]
a, b = (json.load(open(f"{out}/ucs-coarse-{d}/summary.json")) for d in ("cpu", "cuda0"))
for k in ("first_damage_stress", "crack_initiation_stress", "peak_stress", "peak_strain", "damaged_fraction",
          "fragments", "energy_balance_error_max", "wall_seconds"):
    x, y = a.get(k), b.get(k)
    rel = f"{(y - x) / x:+.2e}" if isinstance(x, (int, float)) and isinstance(y, (int, float)) and x else "-"
    print(f"{k:28s} cpu {x!s:>14.12} cuda {y!s:>14.12} relative {rel}")
PY
echo "== 3. ucs at dx 1 mm on the GPU"
gpd run ucs --device cuda:0 --set dx=0.001 --out "$out/ucs-60k-cuda0" --force --quiet
"$py" -c "import json,sys; s=json.load(open(sys.argv[1])); print({k: s[k] for k in ('wall_seconds','particle_steps_per_second','peak_stress','damaged_fraction','fragments')})" "$out/ucs-60k-cuda0/summary.json"
