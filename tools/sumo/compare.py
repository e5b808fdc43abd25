#!/usr/bin/env python3
"""Compare two platoon traces in the SUMO harness's CSV layout.

A trace has the columns `step,time` then `<car>.x,<car>.v,<car>.a,<car>.u`
per car (tools/sumo/plexe_platoon.py writes them; tests/data/sumo/ holds
SUMO's). For each car this prints the largest |dx| and |dv| and the first
step at which each differs at all, and exits 1 when a deviation exceeds the
tolerances (1e-6 m and 1e-9 m/s by default): conformance with SUMO means
the same positions and speeds, so these two decide. The actual and commanded
accelerations are reported too and checked only when asked (u is printed
by SUMO with 6 significant digits, so it is compared at that precision).
Exit 2 when the files cannot be compared (different cars or steps).
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

QUANTITIES = ("x", "v", "a", "u")


@dataclass
class Trace:
    """The columns of one CSV, as floats, keyed by column name."""
    path: Path
    columns: dict[str, list[float]]
    cars: list[str]


@dataclass
class Deviation:
    """Largest deviation of one quantity of one car, and where it starts."""
    largest: float = 0.0
    at_step: int | None = None
    first_step: int | None = None
    over_step: int | None = None
    steps: list[int] = field(default_factory=list)


def read_trace(path: Path) -> Trace:
    """Read a trace; the car names are the column prefixes before `.x`."""
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise ValueError(f"{path}: no data rows")
    head, body = rows[0], rows[1:]
    columns = {name: [float(r[i]) for r in body] for i, name in enumerate(head)}
    cars = [name[:-2] for name in head if name.endswith(".x")]
    missing = [f"{c}.{q}" for c in cars for q in QUANTITIES if f"{c}.{q}" not in columns]
    if "step" not in columns or missing:
        raise ValueError(f"{path}: missing columns {['step'] if 'step' not in columns else missing}")
    return Trace(path, columns, cars)


def check_comparable(ours: Trace, ref: Trace) -> None:
    """Same cars, same steps: otherwise a comparison would mean nothing."""
    if ours.cars != ref.cars:
        raise ValueError(f"different cars: {ours.cars} vs {ref.cars}")
    if ours.columns["step"] != ref.columns["step"]:
        raise ValueError(f"different steps: {len(ours.columns['step'])} rows vs {len(ref.columns['step'])}")


def six_digits(value: float) -> float:
    """A value as SUMO's ParBuffer prints it (std::stringstream: 6 significant digits)."""
    return float(f"{value:.6g}")


def deviation(ours: list[float], ref: list[float], steps: list[float], tol: float,
              rounded: bool = False) -> Deviation:
    """Max |ours - ref|, its step, the first step with any difference and over tol."""
    dev = Deviation()
    for a, b, step in zip(ours, ref, steps):
        d = abs((six_digits(a) if rounded else a) - b)
        k = int(step)
        if d > 0 and dev.first_step is None:
            dev.first_step = k
        if d > tol and dev.over_step is None:
            dev.over_step = k
        if d > dev.largest:
            dev.largest, dev.at_step = d, k
    return dev


def compare(ours: Trace, ref: Trace, tols: dict[str, float | None]) -> bool:
    """Print one line per car and quantity; True when every checked one is within tolerance."""
    steps = ref.columns["step"]
    ok = True
    print(f"compare: {ours.path} vs {ref.path}: {len(ref.cars)} cars, {len(steps)} rows")
    for car in ref.cars:
        parts = []
        for q in QUANTITIES:
            tol = tols[q]
            col = f"{car}.{q}"
            dev = deviation(ours.columns[col], ref.columns[col], steps,
                            tol if tol is not None else float("inf"), rounded=(q == "u"))
            bad = tol is not None and dev.over_step is not None
            ok &= not bad
            first = "-" if dev.first_step is None else str(dev.first_step)
            mark = f" OVER {tol:g} from step {dev.over_step}" if bad else ""
            parts.append(f"|d{q}| {dev.largest:.3g} (first {first}){mark}")
        print(f"  {car}: " + ", ".join(parts))
    return ok


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Two CSVs and the tolerances (x, v checked by default; a, u on request)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("ours", type=Path, help="the trace to check")
    p.add_argument("reference", type=Path, help="the reference trace (e.g. SUMO's)")
    p.add_argument("--tol-x", type=float, default=1e-6, help="metres (default 1e-6)")
    p.add_argument("--tol-v", type=float, default=1e-9, help="m/s (default 1e-9)")
    p.add_argument("--tol-a", type=float, default=None, help="m/s^2 (default: not checked)")
    p.add_argument("--tol-u", type=float, default=None,
                   help="m/s^2, ours rounded to 6 digits first (default: not checked)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """0: within tolerance; 1: over; 2: not comparable."""
    args = parse_args(argv)
    try:
        ours, ref = read_trace(args.ours), read_trace(args.reference)
        check_comparable(ours, ref)
    except (OSError, ValueError) as err:
        print(f"compare: {err}", file=sys.stderr)
        return 2
    tols = {"x": args.tol_x, "v": args.tol_v, "a": args.tol_a, "u": args.tol_u}
    ok = compare(ours, ref, tols)
    print("compare: " + ("within tolerance" if ok else "OVER tolerance"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
