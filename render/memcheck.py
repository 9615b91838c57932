"""Memory check: does rendering many frames grow the process? Prints RSS per render batch.

    python -m gpdwarp.render.memcheck RUN_DIR [--renders 300] [--size 800x800] [--views front,oblique,cut]

Renders the run's frames round-robin (all views per frame) with one FrameRenderer, as `gpdwarp render`
does, and reports the resident set size after the warm-up and at the end. Prints one JSON line last.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
from pathlib import Path


def rss_mib() -> float:
    """Current resident set size [MiB] (Linux /proc; elsewhere the peak from getrusage)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / (2**20 if sys.platform == "darwin" else 2**10)


def measure(run_dir: Path, renders: int = 60, window_size=(400, 400), views=("front", "oblique", "cut"),
            warmup: int = 10, every: int = 10, renderer=None) -> dict:
    """Render `renders` images; RSS after `warmup` renders and after the last. Returns the figures."""
    from gpdwarp.render import frames as F

    frames = F.list_frames(run_dir)
    own = renderer is None
    if own:
        renderer = F.make_renderer(run_dir, frames, window_size=window_size)
    samples = []
    base = None
    try:
        i = 0
        while i < renders:
            frame = frames[(i // len(views)) % len(frames)]
            mesh, cracks = F.read_frame(frame.path), F.read_cracks(frame)
            for view in views:
                if i >= renders:
                    break
                renderer.render(mesh, view, frame.time, cracks=cracks)
                i += 1
                if i == warmup:
                    base = rss_mib()
                if i % every == 0 or i == renders:
                    samples.append((i, round(rss_mib(), 2)))
    finally:
        if own:
            renderer.close()
    end = samples[-1][1]
    base = base if base is not None else samples[0][1]
    n_after = max(1, renders - warmup)
    return {"renders": renders, "warmup": warmup, "rss_after_warmup_mib": round(base, 2), "rss_end_mib": end,
            "growth_mib": round(end - base, 2), "growth_per_render_kib": round((end - base) * 1024 / n_after, 2),
            "samples": samples}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gpdwarp.render.memcheck", description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("--renders", type=int, default=300)
    p.add_argument("--size", default="800x800", help="window WIDTHxHEIGHT in pixels")
    p.add_argument("--views", default="front,oblique,cut")
    args = p.parse_args(argv)
    from gpdwarp.render import frames as F
    from gpdwarp.render.cli import parse_size

    try:
        result = measure(args.run_dir, args.renders, parse_size(args.size), tuple(args.views.split(",")))
    except (F.RenderInputError, ValueError) as exc:
        print(f"memcheck: error: {exc}", file=sys.stderr)
        return 2
    for i, rss in result["samples"]:
        print(f"render {i:5d}: RSS {rss:8.1f} MiB")
    print(json.dumps({k: v for k, v in result.items() if k != "samples"}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
