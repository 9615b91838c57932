"""Shared fixtures: every test that can run on CUDA is parametrised over the devices present.

The suite runs on pytest-xdist's workers (`make test`: one worker a core). Each worker is one
process with its own Warp runtime; it takes one Warp thread for the pair kernels unless
GPDWARP_THREADS says otherwise, so two workers on two cores do not fight over them (results are
bit-identical for any thread count: tests/test_threads_and_reference.py). Tests that share a
module-scoped fixture get an `xdist_group` mark here, so that one worker makes the fixture once.

Order: the tests recorded as slowest in tests/durations.json start first, so that no worker is
left alone with a long test at the end (longest-first scheduling); the others keep their order.
`pytest --store-durations` rewrites the file from the run (setup + call of each test, seconds, on
one worker thread); docs/testing.md's table comes from it.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("GPDWARP_THREADS", "1")

import warp as wp  # noqa: E402

wp.config.quiet = True
wp.config.log_level = getattr(wp, "LOG_WARNING", 30)  # as gpdwarp/cli.py: no start-up banner
wp.init()

DEVICES = ["cpu"] + [str(d) for d in wp.get_cuda_devices()]
DURATIONS = Path(__file__).resolve().parent / "durations.json"


def pytest_addoption(parser):
    parser.addoption("--store-durations", action="store_true",
                     help=f"write each test's setup + call time to {DURATIONS.name} (gpdwarp)")


def pytest_generate_tests(metafunc):
    if "device" in metafunc.fixturenames:
        metafunc.parametrize("device", DEVICES)


def _shares_a_module_run(item) -> bool:
    defs = getattr(item, "_fixtureinfo", None)
    defs = defs.name2fixturedefs if defs else {}
    return any(d and d[-1].scope in ("module", "class") for d in (defs.get(n) for n in item.fixturenames))


def _unit(item) -> str:
    """A test's xdist group (the tests that share a module-scoped fixture are given their module's), else the
    test alone: one block in the order."""
    mark = item.get_closest_marker("xdist_group")
    return (mark.kwargs.get("name") or mark.args[0]) if mark else item.nodeid


def _recorded_id(nodeid: str) -> str:
    return nodeid.split("@", 1)[0]  # xdist's loadgroup appends @group to a grouped test's id


def pytest_collection_modifyitems(session, config, items):
    for item in items:
        if _shares_a_module_run(item) and not item.get_closest_marker("xdist_group"):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
    try:
        recorded = json.loads(DURATIONS.read_text())
    except (OSError, ValueError):
        return
    # A unit moves as one block, so that its fixture is made once also without xdist; the sort is
    # stable: units of equal (or unknown: 0 s) recorded time keep the collection order.
    unit_time: dict[str, float] = {}
    first: dict[str, int] = {}
    for k, item in enumerate(items):
        unit = _unit(item)
        unit_time[unit] = unit_time.get(unit, 0.0) + recorded.get(item.nodeid, 0.0)
        first.setdefault(unit, k)
    items.sort(key=lambda item: (-unit_time[_unit(item)], first[_unit(item)]))


_measured: dict[str, float] = {}


def pytest_runtest_logreport(report):
    if report.when in ("setup", "call"):
        key = _recorded_id(report.nodeid)
        _measured[key] = _measured.get(key, 0.0) + report.duration


def pytest_sessionfinish(session, exitstatus):
    if not session.config.getoption("store_durations") or os.environ.get("PYTEST_XDIST_WORKER"):
        return  # the controller receives every worker's reports and writes once
    rows = sorted(_measured.items(), key=lambda kv: -kv[1])
    DURATIONS.write_text(json.dumps({k: round(v, 2) for k, v in rows}, indent=1) + "\n")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
