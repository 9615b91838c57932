"""Command line: `gpdwarp run SCENE --set key=value ...`, `gpdwarp list`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import warp as wp

from gpdwarp.params import ParameterError, parse_assignments

wp.config.quiet = True  # Warp's start-up banner and module-load lines are not for users

EXIT_BAD_INPUT = 2
EXIT_FAILED_RUN = 3


def _add_run_args(p):
    p.add_argument("scene", help="scene name (see `gpdwarp list`)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene parameter, SI units; repeatable")
    p.add_argument("--out", type=Path, default=None, help="run directory (default runs/SCENE-TIMESTAMP)")
    p.add_argument("--device", default="cpu", help="warp device: cpu (default) or cuda:N")
    p.add_argument("--dt", type=float, default=None, help="time step [s]; at most the stable step (default: the stable step)")
    p.add_argument("--frame-every", type=float, default=None, metavar="SECONDS", help="simulated time between VTK frames")
    p.add_argument("--force", action="store_true", help="replace an existing run directory")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gpdwarp", description="General Particle Dynamics of dynamic rock fracture on Warp")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run_args(sub.add_parser("run", help="run one scene into a run directory"))
    sub.add_parser("list", help="list scenes and their parameters")
    st = sub.add_parser("study", help="run one of the paper's studies and tabulate it next to the paper")
    st.add_argument("name", help="ucs-strain-rate or ucs-heterogeneity")
    st.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="ucs parameter for every case")
    st.add_argument("--out", type=Path, default=None, help="study directory (default runs/study-NAME); complete runs are reused")
    st.add_argument("--workers", type=int, default=2, help="parallel runs (processes), default 2")
    st.add_argument("--device", default="cpu")
    bn = sub.add_parser("bench", help="kernel micro-benchmarks of the step on the UCS specimen")
    bn.add_argument("--device", default="cpu")
    bn.add_argument("--size", action="append", default=None, choices=["7.5k", "60k", "480k"],
                    help="particle count (repeatable; default all three)")
    bn.add_argument("--threads", type=int, default=None, help="CPU threads for the pair kernels (default: all cores)")
    bn.add_argument("--repeat", type=int, default=None, help="timed calls per kernel")
    bn.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    from gpdwarp.render.cli import add_commands

    add_commands(sub)
    return parser


def _device(name: str):
    import warp as wp

    wp.config.quiet = True
    wp.init()
    try:
        return wp.get_device(name)
    except Exception:
        names = [str(d) for d in wp.get_devices()]
        raise ParameterError(f"--device {name!r} is not available; accepted: {', '.join(names)}") from None


def cmd_run(args) -> int:
    from datetime import datetime

    from gpdwarp.runner import Run, SimulationError
    from gpdwarp.scene import get_scene

    scene = get_scene(args.scene)(parse_assignments(args.set))
    device = _device(args.device)
    out = args.out or Path("runs") / f"{args.scene}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    run = Run(scene, out, device=device, dt=args.dt, frame_interval=args.frame_every, force=args.force, quiet=args.quiet)
    try:
        summary = run.execute()
    except SimulationError:
        return EXIT_FAILED_RUN
    if not args.quiet:
        print(f"run directory: {out}")
        for key, value in summary.items():
            if isinstance(value, float):
                print(f"  {key}: {value:.6g}")
    return 0


def cmd_study(args) -> int:
    from gpdwarp.study import run_study

    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is not accepted: a positive integer is")
    _device(args.device)
    out = args.out or Path("runs") / f"study-{args.name}"
    run_study(args.name, out, parse_assignments(args.set), workers=args.workers, device=args.device)
    return 0


def cmd_bench(args) -> int:
    import json

    from gpdwarp.bench import format_report, run_bench

    device = _device(args.device)
    if args.threads is not None and args.threads < 1:
        raise ParameterError(f"--threads = {args.threads} is not accepted: a positive integer is")
    report = run_bench(device, tuple(args.size or ("7.5k", "60k", "480k")), args.threads, args.repeat)
    print(format_report(report))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


def cmd_list(args) -> int:
    import gpdwarp.scenarios  # noqa: F401
    from gpdwarp.scene import SCENES

    for name, cls in sorted(SCENES.items()):
        print(f"{name}: {cls.description}")
        for key, p in cls.params.items():
            print(f"    {key} = {p.default!r} [{p.unit}]  {p.doc}; accepted: {p.accepted()}")
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        from gpdwarp.render.cli import run_render

        return {"run": cmd_run, "list": cmd_list, "study": cmd_study, "bench": cmd_bench, "render": run_render}[args.command](args)
    except ParameterError as exc:
        print(f"gpdwarp: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
