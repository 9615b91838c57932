"""The NSCB at 2.25 m/s under the fault law with options of the law, on the rigid head or between bars.

    python docs/experiments/nscb_fault_options.py head|bars [OPTION=VALUE ...]

OPTION=VALUE: the fault law's own options (gpdwarp/core/laws/fault.py FaultLaw.options), passed to the solver as
strings (mode_rule=..., release=...). Prints the initiation time, the first failure's distance from the notch tip,
the share damaged, the peak crack speed, the ledger's worst error and the three largest pieces as shares of the
disc (dx 1 mm). About 30 s a run.
"""

import sys

from gpdwarp.run.runner import Run
from gpdwarp.scenarios.nscb import NSCB


def main(argv):
    where, opts = argv[0], dict(kv.split("=", 1) for kv in argv[1:])

    class Variant(NSCB):
        def build(self, device):
            model, solver_options = super().build(device)
            solver_options.update(opts)
            return model, solver_options

    params = {"damage_law": "fault", **({"loading": "shpb"} if where == "bars" else {})}
    s = Run(Variant(params), None, quiet=True).execute()
    disc = s["particles"] * 1.0e-9
    print(where, opts, {k: s.get(k) for k in ("crack_initiation_time", "first_damage_distance_from_tip",
                                              "damaged_fraction", "peak_crack_speed", "energy_balance_error_max")},
          "pieces", [round(v / disc, 3) for v in sorted(s["fragment_volumes"], reverse=True)[:3]])


if __name__ == "__main__":
    main(sys.argv[1:])
