"""Result objects: JSON documents in the CLI's shapes, with attribute access,
and traces that numpy views without copying the bytes Rust filled."""

from __future__ import annotations

import json
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence


def _wrap(v: Any) -> Any:
    if isinstance(v, dict):
        return Report(v)
    if isinstance(v, list):
        return [_wrap(x) for x in v]
    return v


class Report(Mapping[str, Any]):
    """A JSON document of the CLI (``--format json``), read-only.

    Fields are attributes (``report.outcome``) and items (``report["box"]``,
    for names that are Python keywords). ``to_dict()`` gives plain JSON values.
    """

    __slots__ = ("_d",)

    def __init__(self, d: Dict[str, Any]) -> None:
        object.__setattr__(self, "_d", d)

    def __getitem__(self, key: str) -> Any:
        return _wrap(self._d[key])

    def __getattr__(self, name: str) -> Any:
        try:
            return _wrap(self._d[name])
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no field {name!r}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("reports are read-only")

    def __iter__(self) -> Iterator[str]:
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __dir__(self) -> List[str]:
        return sorted(set(self._d) | set(super().__dir__()))

    def to_dict(self) -> Dict[str, Any]:
        """The document as plain dicts and lists (traces left out)."""
        return json.loads(json.dumps(self._d, default=lambda _: None))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({json.dumps(self.to_dict(), indent=1)[:2000]})"


class Trace:
    """A recorded run: one row per step, one column per signal (``time``,
    every unit output, ``gap.carN``, ``<attack>.active``), as ``simulate --csv``."""

    def __init__(self, columns: Sequence[str], raw: bytes) -> None:
        self._columns = list(columns)
        self._raw = raw
        self._array: Any = None

    @property
    def columns(self) -> List[str]:
        """The column names, in order."""
        return list(self._columns)

    @property
    def rows(self) -> int:
        """The number of rows (steps run + 1)."""
        return len(self._raw) // (8 * max(1, len(self._columns)))

    def __len__(self) -> int:
        return self.rows

    def to_numpy(self) -> Any:
        """A read-only ``(rows, columns)`` float64 array viewing the trace's bytes (no copy)."""
        if self._array is None:
            import numpy as np

            a = np.frombuffer(self._raw, dtype=np.float64)
            self._array = a.reshape(self.rows, len(self._columns))
        return self._array

    def column(self, name: str) -> Any:
        """One column as a numpy array (a view)."""
        try:
            i = self._columns.index(name)
        except ValueError:
            raise KeyError(f"no column {name!r}; the columns are {', '.join(self._columns)}") from None
        return self.to_numpy()[:, i]

    def to_pandas(self) -> Any:
        """A pandas DataFrame of the trace (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.to_numpy(), columns=self._columns)

    def to_polars(self) -> Any:
        """A polars DataFrame of the trace (needs polars)."""
        import polars as pl

        a = self.to_numpy()
        return pl.DataFrame({c: a[:, i] for i, c in enumerate(self._columns)})

    def __repr__(self) -> str:
        return f"Trace({self.rows} rows x {len(self._columns)} columns)"


class Summary(Report):
    """What a run did: ``collision`` (or None), ``min_gaps``, ``broken``,
    ``final_spacing``, ... as ``simulate --format json``'s ``summary``, plus
    ``collision_text`` (``"car1 hit leader"``). ``str()`` is the CLI's text summary."""

    __slots__ = ("_text",)

    def __init__(self, d: Dict[str, Any], text: str) -> None:
        super().__init__(d)
        object.__setattr__(self, "_text", text)

    def __str__(self) -> str:
        return self._text.rstrip("\n")


class Simulation(Trace):
    """The result of :func:`platoon.simulate`: the trace, its summary and the properties' verdicts."""

    def __init__(self, doc: Dict[str, Any], text: str, columns: Sequence[str], raw: bytes, svg: Any) -> None:
        super().__init__(columns, raw)
        self.document = Report(doc)
        """The whole ``simulate --format json`` document (without its rows)."""
        summary = dict(doc["summary"])
        summary["collision_text"] = doc.get("collision_text")
        self.summary = Summary(summary, text)
        self.properties: List[Report] = [Report(p) for p in doc.get("properties", [])]
        self._svg = svg

    @property
    def collision(self) -> Optional[Report]:
        """The first collision (front, rear, time, after_attack), or None."""
        return self.summary.collision

    def svg(self) -> str:
        """The CLI's figure of the run (``simulate --plot``) as SVG text."""
        return self._svg()

    def plot(self, signals: Sequence[str] = ("x", "v", "gap"), ax: Any = None) -> Any:
        """Plots positions, speeds and gaps over time with matplotlib (needs matplotlib).

        Returns the matplotlib Figure.
        """
        import matplotlib.pyplot as plt

        a = self.to_numpy()
        t = a[:, 0]
        picked = {
            s: [i for i, c in enumerate(self._columns) if c.endswith("." + s) or (s == "gap" and c.startswith("gap."))]
            for s in signals
        }
        if ax is None:
            fig, axes = plt.subplots(len(signals), 1, sharex=True, figsize=(8, 2.4 * len(signals)))
            axes = [axes] if len(signals) == 1 else list(axes)
        else:
            axes = [ax] if not isinstance(ax, (list, tuple)) else list(ax)
            fig = axes[0].figure
        for s, axis in zip(signals, axes):
            for i in picked[s]:
                axis.plot(t, a[:, i], label=self._columns[i], linewidth=1)
            axis.set_ylabel(s)
            axis.legend(fontsize="x-small", loc="best")
        c = self.collision
        if c is not None:
            for axis in axes:
                axis.axvline(c["time"], color="red", linestyle="--", linewidth=0.8)
        axes[-1].set_xlabel("time (s)")
        title = self.document.scenario
        if self.summary.collision_text:
            title += f": {self.summary.collision_text} at t = {c['time']} s"
        axes[0].set_title(title)
        return fig

    def __repr__(self) -> str:
        return f"Simulation({self.document.scenario!r}, {self.rows} rows, collision={self.summary.collision_text!r})"


class SweepResult:
    """The result of :func:`platoon.sweep`: one row per run, as ``sweep --format json``."""

    def __init__(self, keys: Sequence[str], rows: List[Dict[str, Any]]) -> None:
        self.keys = list(keys)
        self.rows: List[Report] = [Report(r) for r in rows]

    def __len__(self) -> int:
        return len(self.rows)

    def to_pandas(self) -> Any:
        """A pandas DataFrame, one row per run (needs pandas)."""
        import pandas as pd

        return pd.DataFrame([r.to_dict() for r in self.rows])

    def to_polars(self) -> Any:
        """A polars DataFrame, one row per run (needs polars)."""
        import polars as pl

        return pl.DataFrame([r.to_dict() for r in self.rows])

    def __repr__(self) -> str:
        return f"SweepResult({len(self.rows)} runs over {', '.join(self.keys)})"
