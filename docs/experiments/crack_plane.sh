#!/bin/sh
# Does a crack-plane damage law stop the pulverisation of the ucs specimen? (docs/fracture.md)
#
# crack_plane.patch (against commit c6c1b5d) adds the damage law `damage_law=crack-plane`: a
# particle that meets the 3D Hoek-Brown criterion does not lose all its traction; it cracks on
# one plane (normal to the most tensile principal stress in tension, on the Hoek-Brown
# envelope's Mohr-Coulomb plane in shear, stored in the reference configuration), and the
# pairs whose segment crosses a crack tile of radius 0.75 dx, half a spacing from the
# particle's centre, are cut in both directions (kernels/correction.py of the patch). The
# particle stays part of the rock with the stress of a crack-face particle. With
# GPDWARP_CRACK_RELEASE=1 a cracked particle that meets the criterion again is released as
# under the paper's law; with 0 it never is (one crack per particle, for good).
#
#   sh docs/experiments/crack_plane.sh [WORKTREE]     # ~6 minutes on 2 cores, incl. a venv
#
# It checks the patched commit out into WORKTREE (default /tmp/gpdwarp-crack-plane), builds its
# .venv and runs ucs (omega 20, seed 1, dx 2 mm) at 2 and 20 m/s with either switch.
set -e
repo=$(cd "$(dirname "$0")/../.." && pwd)
work=${1:-/tmp/gpdwarp-crack-plane}
if [ ! -d "$work" ]; then
    git -C "$repo" worktree add --detach "$work" c6c1b5d
    git -C "$work" apply "$repo/docs/experiments/crack_plane.patch"
fi
cd "$work"
make --quiet .venv/.installed
echo "| release on a second failure | speed (m/s) | peak (MPa) | failed | released | fragments | max energy balance error |"
echo "|---|---|---|---|---|---|---|"
for speed in 2 20; do
    for release in 1 0; do
        out="runs/crack-plane-v$speed-r$release"
        GPDWARP_CRACK_RELEASE=$release .venv/bin/python -m gpdwarp run ucs --set damage_law=crack-plane \
            --set speed=$speed --set omega=20 --set seed=1 --out "$out" --force --quiet
        .venv/bin/python - "$out/summary.json" "$release" "$speed" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"| {'yes' if sys.argv[2] == '1' else 'no'} | {sys.argv[3]} | {s['peak_stress'] / 1e6:.1f} | {s['damaged_fraction']:.1%} "
      f"| {s['released_fraction']:.1%} | {s['fragments']} | {s['energy_balance_error_max']:+.3f} |")
PY
    done
done
