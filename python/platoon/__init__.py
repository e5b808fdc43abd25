"""platoon: simulate, verify and find certified attack thresholds of CACC
platoons under data-alteration attacks, from Python.

Nothing of the model is written in Python: every call goes to the Rust
crates (``platoon-model``, ``platoon-sim``, ``platoon-reach``) that the
``platoon`` CLI runs, with the GIL released, and returns the CLI's JSON
documents as :class:`Report` objects and traces as numpy views.

    >>> import platoon
    >>> r = platoon.simulate(platoon.Scenario.load("paper/speed-plus-permanent"))
    >>> r.summary.collision_text
    'car1 hit leader'
"""

from __future__ import annotations

import json
import math
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

from . import _platoon
from ._platoon import Scenario
from ._reports import Report, Simulation, Summary, SweepResult, Trace
from .errors import InputError, PlatoonError, PropertyError, ReachError, ScenarioError, SimError

__version__ = "0.1.0"

VaryValues = Union[str, Iterable[float]]
"""A varied key's values: ``"START:STOP:STEP"`` (both ends included), ``"V1,V2,..."``,
or a sequence of numbers (a list, a range, a numpy array)."""


def specs() -> List[Tuple[str, str]]:
    """The bundled scenarios as (name, description), as ``platoon specs`` lists them.

    Any name loads with :meth:`Scenario.load`, from any directory.
    """
    return _platoon.specs()


def spec_text(name: str) -> str:
    """The TOML text of a bundled scenario (``platoon specs NAME``)."""
    text = _platoon.spec_text(name)
    if text is None:
        raise ScenarioError(f"no bundled scenario `{name}`", help="`platoon.specs()` lists them", file=name)
    return text


def _properties(p: Union[None, str, Sequence[str]]) -> Optional[List[str]]:
    if p is None:
        return None
    return [p] if isinstance(p, str) else list(p)


def simulate(
    scenario: Scenario,
    properties: Union[None, str, Sequence[str]] = None,
    stop_at_collision: bool = False,
) -> Simulation:
    """Runs the scenario once (the CLI's ``platoon simulate``).

    Args:
        scenario: the scenario (every parameter a point).
        properties: built-in names, scenario property names or formulas to
            evaluate on the run; default: the scenario's own [[property]] list.
        stop_at_collision: end the run at the first collision.

    Returns:
        a :class:`Simulation`: ``.summary`` (collision, min gaps, broken platoon),
        ``.properties`` (satisfied, robustness, decided_at), ``.columns``,
        ``.to_numpy()``, ``.to_pandas()``, ``.plot()``.

    Raises:
        SimError: an uncertain parameter, or a diverged run.
        PropertyError: a property that does not resolve.
    """
    doc, text, (columns, raw) = _platoon.simulate(scenario, _properties(properties), stop_at_collision)
    return Simulation(
        json.loads(doc),
        text,
        columns,
        raw,
        lambda: _platoon.simulate_svg(scenario, stop_at_collision),
    )


def _attach_trace(cex: Optional[Dict[str, Any]], trace: Optional[Tuple[List[str], bytes]]) -> None:
    if cex is not None and trace is not None:
        cex["trace"] = Trace(*trace)


def verify(
    scenario: Scenario,
    properties: Union[None, str, Sequence[str]] = None,
    domain: str = "affine",
    max_splits: int = 64,
    timeout: Optional[float] = None,
    stealthy: bool = False,
) -> Report:
    """Proves or refutes properties for every value in the scenario's box (``platoon verify``).

    Returns the ``verify --format json`` document: ``outcome`` (PROVED, REFUTED
    or UNKNOWN over all properties), ``box``, and ``results``, one per property
    with ``outcome``, ``stop``, ``reason``, ``margin``, ``counterexample`` (with
    its replayed ``trace``: a :class:`Trace`), ``undecided``, ``boxes_proved``.

    Args:
        domain: ``"affine"`` or ``"interval"``.
        max_splits: bisections of the box allowed per property before UNKNOWN.
        timeout: seconds per property before UNKNOWN (None: no limit).
        stealthy: only the attacks no detector notices count (``--stealthy``):
            a counterexample keeps every detector silent to the horizon.
    """
    doc, traces = _platoon.verify(
        scenario, _properties(properties), domain, max_splits, timeout, stealthy
    )
    d = json.loads(doc)
    for result, trace in zip(d["results"], traces):
        _attach_trace(result.get("counterexample"), trace)
    return Report(d)


def threshold(
    scenario: Scenario,
    attack: Optional[str] = None,
    direction: Optional[str] = None,
    property: str = "no-collision",
    eps: float = 1e-3,
    max: Optional[float] = None,
    timeout: Optional[float] = None,
    stealthy: bool = False,
    tolerance: Optional[str] = None,
    gain: Optional[str] = None,
) -> Report:
    """The certified threshold of an attack's value (``platoon threshold``).

    Returns the ``threshold --format json`` document: ``outcome`` (certified,
    no-violation, violated-without-attack, unknown), the bracket ``safe`` (proved
    for every value up to it) and ``report["unsafe"]`` (a replayed
    counterexample, with its ``trace``), ``method``, ``reach_passes``.

    Args:
        attack: the attack searched (default: the scenario's only one).
        direction: ``"up"`` or ``"down"`` (default: the sign of the scenario's value).
        property: the property that must hold.
        eps: the largest bracket width.
        max: the largest magnitude searched (default by the attacked signal).
        timeout: seconds before UNKNOWN with the bracket so far.
        stealthy: only the attacks no detector notices count.
        tolerance: search this detector's tolerance instead of an attack's
            value (``--tolerance``): the largest for which the property holds.
        gain: search this gain instead (``--gain``, e.g. ``"car2.controller.kd"``)
            from its scenario value towards ``max`` (required, the far end):
            every gain in between proved, a farther one refuted and replayed.
    """
    doc, trace = _platoon.threshold(
        scenario, attack, direction, property, eps, max, timeout, stealthy, tolerance, gain
    )
    d = json.loads(doc)
    _attach_trace(d.get("counterexample"), trace)
    return Report(d)


def worst(
    scenario: Scenario,
    property: str = "no-collision",
    stealthy: bool = False,
    domain: str = "affine",
    eps: float = 1e-3,
    max_splits: int = 64,
    timeout: Optional[float] = None,
) -> Report:
    """The certified worst value of an invariant (``platoon worst``): by
    default the smallest gap any attack of the set can force.

    Returns the ``worst --format json`` document: ``outcome`` (``certified``
    when ``upper - lower <= eps``, else ``unknown`` with ``reason``), ``lower``
    (proved: every run keeps every atom at or above it), ``upper`` (the
    ``witness``'s value: a replayed run reaches it, with its ``trace``),
    ``method``, ``box``.

    Args:
        property: the invariant (a built-in, a [[property]] name, or ``always (...)``).
        stealthy: only the runs during which every detector stays silent count.
        domain: ``"affine"`` or ``"interval"``.
        eps: the bracket's width to reach, in the atoms' units.
        max_splits: bisections of the box allowed.
        timeout: seconds before the bracket so far is returned.
    """
    doc, trace = _platoon.worst(scenario, property, stealthy, domain, eps, max_splits, timeout)
    d = json.loads(doc)
    _attach_trace(d.get("witness"), trace)
    return Report(d)


def paper(semantics: str = "authors", eps: float = 1e-3) -> List[Report]:
    """The paper's Section 4 study (``platoon paper``): its 12 cells, each with
    the probe run (collision, cars, time after the attack, broken) and the
    certified threshold, as the rows of ``paper.json``.

    Args:
        semantics: ``"authors"`` (the Jacobi master, as Maestro) or ``"synchronous"``.
        eps: the width of the threshold brackets.
    """
    return [Report(c) for c in json.loads(_platoon.paper(semantics, eps))]


def _number(v: Any) -> str:
    x = float(v)
    if not math.isfinite(x):
        raise InputError(f"vary value {v!r} is not finite")
    return repr(x)


def vary_args(vary: Mapping[str, VaryValues]) -> List[str]:
    """``{"attack1.value": [1, 2]}`` as the CLI's ``--vary`` arguments (``attack1.value=1.0,2.0``)."""
    if not vary:
        raise InputError("vary: nothing to vary", help='e.g. vary={"attack1.value": "0:40:0.5"}')
    out = []
    for key, values in vary.items():
        if isinstance(values, str):
            out.append(f"{key}={values}")
        else:
            out.append(f"{key}=" + ",".join(_number(v) for v in values))
    return out


def grid_points(vary: Mapping[str, VaryValues]) -> Tuple[List[str], List[List[float]]]:
    """The keys and points of a grid, in the CLI's order (the last key varies fastest)."""
    return _platoon.grid_points(vary_args(vary))


def sweep(
    scenario: Scenario,
    vary: Mapping[str, VaryValues],
    stop_at_collision: bool = False,
) -> SweepResult:
    """Simulates every point of a cartesian product of values (``platoon sweep``),
    in parallel on all cores inside Rust, with the GIL released.

    Args:
        vary: key -> values, e.g. ``{"attack1.value": "0:40:0.5"}`` or
            ``{"gains.wn": [0.1, 0.2], "attack1.value": range(10)}``.

    Returns:
        a :class:`SweepResult` (``.rows`` as ``sweep --format json``, ``.to_pandas()``).
    """
    args = vary_args(vary)
    rows = json.loads(_platoon.sweep(scenario, args, stop_at_collision))
    return SweepResult([a.split("=", 1)[0].strip() for a in args], rows)


__all__ = [
    "Scenario",
    "Report",
    "Simulation",
    "Summary",
    "SweepResult",
    "Trace",
    "PlatoonError",
    "ScenarioError",
    "PropertyError",
    "SimError",
    "ReachError",
    "InputError",
    "specs",
    "spec_text",
    "simulate",
    "verify",
    "threshold",
    "worst",
    "paper",
    "sweep",
    "grid_points",
    "vary_args",
]
