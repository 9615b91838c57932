"""Placement: the ucs-elastic and ucs scenes moved by metres, with the kernels on float32 offsets
from the model origin (today) and on absolute float32 coordinates (before: the model origin forced
to 0, reproduced here by a wrapper). Prints a markdown table; docs/method.md quotes it.

    .venv/bin/python docs/experiments/placement.py      # about 1 minute on 2 cores
"""

import gpdwarp.scenarios.ucs as ucs_module
import gpdwarp.scenarios.ucs_elastic as elastic_module
from gpdwarp.run.runner import Run
from gpdwarp.scenarios import get_scene


def absolute(original):
    def build(*args, **kwargs):
        builder, positions, probe = original(*args, **kwargs)
        builder.origin = (0.0, 0.0, 0.0)  # the kernels see the user's coordinates in float32
        return builder, positions, probe
    return build


def main():
    print("| scene | origin (m) | kernels on | E (GPa) | nu | peak (MPa) | damaged |")
    print("|---|---|---|---|---|---|---|")
    for scene, module, base in (("ucs-elastic", elastic_module, {"dx": 0.002}), ("ucs", ucs_module, {"dx": 0.004})):
        original = module.prism_between_platens
        for origin in (0.0, 3.0, -3.0):
            for mode in ("offsets", "absolute"):
                if origin == 0.0 and mode == "absolute":
                    continue  # the same numbers at the origin
                module.prism_between_platens = absolute(original) if mode == "absolute" else original
                params = {**base, "origin_x": origin, "origin_y": origin, "origin_z": origin}
                out = Run(get_scene(scene)(params), None, quiet=True).execute()
                module.prism_between_platens = original
                e = out.get("youngs_modulus_measured")
                nu = out.get("poisson_ratio_measured")
                peak = out.get("peak_stress")
                dmg = out.get("damaged_fraction")
                print(f"| {scene} (dx {base['dx'] * 1e3:g} mm) | {origin:+g} | {mode} | "
                      f"{'-' if e is None else f'{e / 1e9:.4f}'} | {'-' if nu is None else f'{nu:.5f}'} | "
                      f"{'-' if peak is None else f'{peak / 1e6:.2f}'} | {'-' if dmg is None else f'{dmg:.1%}'} |",
                      flush=True)


if __name__ == "__main__":
    main()
