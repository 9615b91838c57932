"""The suite's slowest tests, as a markdown table: each test's time and what it asserts.

    python docs/experiments/suite_durations.py [--top 20] [--json tests/durations.json]

Reads the times `make test PYTEST_ADDOPTS=--store-durations` (or `pytest --store-durations`) wrote
to tests/durations.json: setup + call of each test in seconds, on one xdist worker with one Warp
thread (tests/conftest.py). "What it asserts" is the first sentence of the test's docstring, or
its name read as words when it has none.
"""

from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def first_sentence(nodeid: str) -> str:
    path, _, rest = nodeid.partition("::")
    name = rest.split("[", 1)[0]
    tree = ast.parse((ROOT / path).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.name == name:
            doc = ast.get_docstring(node)
            if doc:
                text = " ".join(doc.split())
                end = text.find(". ")
                text = text if end < 0 else text[: end + 1]
                return text if len(text) <= 140 else text[:137].rsplit(" ", 1)[0] + " ..."
    return name.removeprefix("test_").replace("_", " ")


def table(durations: dict[str, float], top: int) -> str:
    rows = sorted(durations.items(), key=lambda kv: -kv[1])[:top]
    lines = ["| # | test | s | what it asserts |", "| --- | --- | ---: | --- |"]
    for k, (nodeid, seconds) in enumerate(rows, 1):
        what = first_sentence(nodeid).replace("|", "\\|")
        lines.append(f"| {k} | `{nodeid.removeprefix('tests/')}` | {seconds:.1f} | {what} |")
    total = sum(durations.values())
    lines.append(f"\n{len(durations)} tests, {total:.0f} s of test time in all; the {top} above {sum(s for _, s in rows):.0f} s.")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=str(ROOT / "tests" / "durations.json"))
    ap.add_argument("--top", type=int, default=20)
    args = ap.parse_args()
    print(table(json.loads(Path(args.json).read_text()), args.top))


if __name__ == "__main__":
    main()
