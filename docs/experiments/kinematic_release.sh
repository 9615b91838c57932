#!/bin/sh
# Does a strain estimate that does not jump when a neighbour is released stop the
# pulverisation of the ucs specimen? (docs/fracture.md)
#
# kinematic_release.patch (against commit 3db255e) keeps a released particle in its
# neighbours' deformation gradients, correction matrices and force sums, at zero stress (its
# own stress and its share of every pair force are zero; it moves with the rock as a node of
# the displacement field), until its crack opens: a pair with a released end is cut once it
# stretches beyond sigma_t / E (the strain at which intact rock fails in uniaxial tension,
# 2.1e-4), and a released particle with a cut pair then also cuts the intact pairs passing by
# it (the Gabriel test of kernels/correction.py), so that fragments can separate. No
# correction matrix is re-formed on a release, only on an opening.
#
#   sh docs/experiments/kinematic_release.sh [WORKTREE]     # ~4 minutes on 2 cores, incl. a venv
#
# It checks the patched commit out into WORKTREE (default /tmp/gpdwarp-kinematic-release),
# builds its .venv and runs ucs (omega 20, seed 1, dx 2 mm) at 0.4, 2 and 20 m/s.
set -e
repo=$(cd "$(dirname "$0")/../.." && pwd)
work=${1:-/tmp/gpdwarp-kinematic-release}
if [ ! -d "$work" ]; then
    git -C "$repo" worktree add --detach "$work" 3db255e
    git -C "$work" apply "$repo/docs/experiments/kinematic_release.patch"
fi
cd "$work"
make --quiet .venv/.installed
echo "| speed (m/s) | peak (MPa) | damaged | fragments | energy balance error |"
echo "|---|---|---|---|---|"
for speed in 0.4 2 20; do
    out="runs/kinematic-release-v$speed"
    .venv/bin/python -m gpdwarp run ucs --set speed=$speed --set omega=20 --set seed=1 --out "$out" --force --quiet
    .venv/bin/python - "$out/summary.json" "$speed" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]} | {s['peak_stress'] / 1e6:.1f} | {s['damaged_fraction']:.1%} | {s['fragments']} "
      f"| {s['energy_balance_error_min']:+.3f} .. {s['energy_balance_error_max']:+.3f} |")
PY
done
