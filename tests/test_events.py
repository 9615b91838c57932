"""The run's events (gpdwarp/parts/fracture.py RunEvents): a frame at each, and the strip drawn at them."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from gpdwarp.parts.fracture import EVENTS, INITIATION_FRACTION, RunEvents


def rows(loads, damage):
    return [{"time": 1e-6 * k, "step": 10 * k, "load": p, "damaged_fraction": d}
            for k, (p, d) in enumerate(zip(loads, damage))]


def test_events_come_in_order_at_the_first_record_each_holds():
    """A load that rises to 100, falls through 70 and 30, with the damage starting at 0.0005 and passing the
    initiation fraction (1e-3) two records later: each event at the first record at which it holds, the peak
    the record of the largest load, dated when the load has fallen to 70% of it; a history replayed gives the
    same events."""
    loads = [0, 40, 80, 95, 100, 90, 65, 50, 25, 10]
    damage = [0, 0, 0, 5e-4, 5e-4, INITIATION_FRACTION, 0.01, 0.1, 0.5, 0.8]
    ev = RunEvents("load")
    seen = [ev.update(r) for r in rows(loads, damage)]
    assert seen[3] == ["first_damage"] and seen[5] == ["initiation"]
    assert seen[6] == ["peak", "post_peak_70"] and seen[8] == ["post_peak_30"]
    assert [k for k in EVENTS if k in ev.events] == list(EVENTS)
    assert ev.events["peak"]["step"] == 40 and ev.events["peak"]["load"] == 100
    again = RunEvents("load")
    for r in rows(loads, damage):
        again.update(r)
    assert again.events == ev.events


def test_a_run_whose_load_never_falls_gets_its_peak_at_the_end():
    """No fall to 70%: the peak is named at the end (finish), at the largest load; without damage there is no
    first failure and no near-peak refinement."""
    ev = RunEvents("load")
    for r in rows([0, 50, 80, 79], [0, 0, 0, 0]):
        ev.update(r)
        assert not ev.near_peak(r)
    assert ev.finish() == ["peak"] and ev.events["peak"]["load"] == 80 and set(ev.events) == {"peak"}


def test_a_ucs_run_writes_a_frame_at_each_event_and_the_strip_shows_them(tmp_path):
    """ucs at dx 5 mm (480 particles, 2 m/s): events.json lists the five events in time order, each with a frame
    the run wrote (frames.pvd lists it); the peak's frame is the summary's peak record (frames come every
    1/8 of the frame interval near the peak; measured: the same step); the strip's choice is those frames
    with their labels."""
    from gpdwarp.render import frames as F
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    out = tmp_path / "run"
    summary = Run(UCS({"dx": 0.005}), out, quiet=True).execute()
    events = json.loads((out / "events.json").read_text())["events"]
    assert list(events) == list(EVENTS)
    times = [events[k]["time"] for k in EVENTS]
    assert times == sorted(times)
    listed = {d.get("file") for d in ET.parse(out / "frames.pvd").getroot().iter("DataSet")}
    assert all(events[k]["frame"] in listed for k in EVENTS)
    assert events["peak"]["time"] == pytest.approx(summary["peak_time"], abs=0.5 * UCS({"dx": 0.005}).frame_interval / 8)
    assert events["post_peak_30"]["load"] < 0.3 * events["peak"]["load"] < events["post_peak_70"]["load"]
    chosen = F.strip_choice(F.list_frames(out), 5, F.run_events(out))
    assert [label for _, label in chosen] == list(F.EVENT_LABELS.values())
    assert [f.path.name for f, _ in chosen] == [events[k]["frame"].split("/")[-1] for k in EVENTS]


def test_frames_written_at_events_do_not_change_the_run(tmp_path):
    """A frame counts the fragments for its labels; the history's fragment count (and so when the run
    stops, on the fragments settling) is refreshed on the probe's own schedule only, so a run that writes
    frames (at its events and near the peak) records the same rows as one that writes none. Exact: the same
    kernels on the same states. Before it was so, this case (frames every 1.3 us) stopped at 108.6 us instead
    of 89.1 us, and make run's case with its event frames at 156.6 us instead of 133.1 us."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    params = {"dx": 0.005, "speed": 4.0}
    bare = Run(UCS(params), None, quiet=True)
    a = bare.execute()
    framed = Run(UCS(params), tmp_path / "run", quiet=True, frame_interval=1.3e-6)
    b = framed.execute()
    assert (tmp_path / "run" / "events.json").is_file()
    for key in ("peak_stress", "fragments", "simulated_time", "damaged_fraction", "energy_balance_error"):
        assert a[key] == b[key], key
    assert [r["fragments"] for r in bare.history] == [r["fragments"] for r in framed.history]
