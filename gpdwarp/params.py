"""Scene parameters as typed data with units and accepted ranges.

Values arrive as strings (CLI `--set key=value`) or JSON/TOML scalars and are converted by
type, never evaluated. A bad value raises ParameterError naming the parameter, the value
and what is accepted; the CLI turns it into exit code 2 before anything is written.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass


class ParameterError(ValueError):
    """A parameter is unknown, malformed or out of its accepted range."""


@dataclass(frozen=True)
class Param:
    """One scene parameter: default, SI unit, accepted range and meaning."""

    default: object
    unit: str
    doc: str
    kind: type = float
    low: float | None = None  # accepted range; None = unbounded
    high: float | None = None
    low_open: bool = False  # True: value must be > low (not >=)
    high_open: bool = False
    optional: bool = False  # None allowed (meaning "scene's choice")

    def accepted(self) -> str:
        if self.kind is bool:
            return "true or false"
        if self.kind is int and self.low is None and self.high is None:
            return "an integer"
        lo = "" if self.low is None else f"{self.low:g} {'<' if self.low_open else '<='} "
        hi = "" if self.high is None else f" {'<' if self.high_open else '<='} {self.high:g}"
        what = "an integer" if self.kind is int else "a number"
        text = f"{what} with {lo}value{hi}" if (lo or hi) else what
        return text + (" (or 'none' for the scene's choice)" if self.optional else "") + (f" [{self.unit}]" if self.unit else "")

    def convert(self, name: str, raw):
        if raw is None or (isinstance(raw, str) and raw.strip().lower() in ("none", "auto", "")):
            if self.optional:
                return None
            raise ParameterError(f"parameter '{name}' needs a value: {self.accepted()}")
        try:
            if self.kind is bool:
                if isinstance(raw, bool):
                    value = raw
                elif str(raw).strip().lower() in ("1", "true", "yes", "on"):
                    value = True
                elif str(raw).strip().lower() in ("0", "false", "no", "off"):
                    value = False
                else:
                    raise ValueError
            elif self.kind is int:
                if isinstance(raw, bool):
                    raise ValueError
                f = float(raw)
                if not f.is_integer():
                    raise ValueError
                value = int(f)
            else:
                if isinstance(raw, bool):
                    raise ValueError
                value = float(raw)
                if not math.isfinite(value):
                    raise ValueError
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(f"parameter '{name}' = {raw!r} is not {self.accepted()}") from None
        if self.kind is not bool:
            bad_low = self.low is not None and (value <= self.low if self.low_open else value < self.low)
            bad_high = self.high is not None and (value >= self.high if self.high_open else value > self.high)
            if bad_low or bad_high:
                raise ParameterError(f"parameter '{name}' = {raw!r} is out of range: accepted is {self.accepted()}")
        return value


def resolve(schema: dict[str, Param], overrides: dict, scene: str = "") -> dict:
    """Defaults of `schema` with `overrides` applied and checked; unknown keys are refused."""
    values = {k: p.default for k, p in schema.items()}
    for key, raw in overrides.items():
        if key not in schema:
            close = difflib.get_close_matches(key, list(schema), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            known = ", ".join(sorted(schema))
            raise ParameterError(f"unknown parameter '{key}' for scene '{scene}'{hint} (known: {known})")
        values[key] = schema[key].convert(key, raw)
    return values


def parse_assignments(items: list[str]) -> dict[str, str]:
    """['speed=2', 'omega=20'] -> {'speed': '2', 'omega': '20'}."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(f"--set {item!r} is not of the form key=value")
        key, value = item.split("=", 1)
        key = key.strip().replace("-", "_")
        if not key:
            raise ParameterError(f"--set {item!r} has an empty key")
        out[key] = value.strip()
    return out
