"""Design-space exploration on Dask: grids of certified thresholds,
verifications or simulations, one Dask task per chunk of cells.

Each task calls the Rust core once for its whole chunk (no Python per cell),
so a grid runs wherever a ``distributed.Client`` points: this machine
(``client=None`` starts a ``LocalCluster``), a cluster by address, SLURM
through dask-jobqueue, Kubernetes. A cell that fails is a row with its
``error`` and ``error_kind``, never a lost grid. With ``out``, each chunk is
written to its own Parquet file when it finishes, and a rerun skips the
chunks whose file is there.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence

from . import _platoon
from ._platoon import Scenario
from . import VaryValues, grid_points
from .errors import InputError

TASKS = ("threshold", "verify", "simulate")

#: Cells per chunk when not given: enough work per task (a threshold takes
#: about 6 ms) to make Dask's per-task overhead (about 1 ms) small.
DEFAULT_CHUNK = 200


def _chunk_name(scenario: Scenario, task: str, options: str, keys: Sequence[str], points: Sequence[Sequence[float]], i: int) -> str:
    """A chunk's file name: its index and a digest of everything that decides its rows,
    so a rerun of another grid into the same folder never reuses stale results."""
    h = hashlib.sha256()
    for part in (scenario.source, scenario.text, json.dumps(scenario.sets), task, options, json.dumps(list(keys)), json.dumps([list(p) for p in points])):
        h.update(part.encode())
        h.update(b"\0")
    return f"chunk-{i:06d}-{h.hexdigest()[:16]}.parquet"


def run_chunk(
    scenario: Scenario,
    task: str,
    keys: Sequence[str],
    points: Sequence[Sequence[float]],
    options: str = "{}",
    threads: int = 1,
    path: Optional[str] = None,
) -> Any:
    """One chunk: its cells computed by the Rust core, as a pandas DataFrame
    (written to ``path`` as Parquet, atomically, when given). This is the
    function each Dask task runs."""
    import pandas as pd

    rows = json.loads(_platoon.cells(scenario, task, list(keys), [list(p) for p in points], options, threads))
    df = pd.DataFrame(rows)
    if path is not None:
        tmp = f"{path}.{os.getpid()}.tmp"
        df.to_parquet(tmp, index=False)
        os.replace(tmp, path)
    return df


def _chunks(n: int, size: int) -> List[range]:
    return [range(s, min(n, s + size)) for s in range(0, n, size)]


def _options(task: str, options: Dict[str, Any]) -> str:
    if task not in TASKS:
        raise InputError(f"task `{task}`: expected one of {', '.join(TASKS)}")
    return json.dumps(options, sort_keys=True)


def grid(
    scenario: Scenario,
    vary: Mapping[str, VaryValues],
    task: str = "threshold",
    client: Any = None,
    out: Optional[str] = None,
    chunk_size: Optional[int] = None,
    threads: int = 1,
    progress: bool = False,
    **options: Any,
) -> Any:
    """Runs ``task`` at every point of the grid ``vary`` on Dask; one row per cell.

    Args:
        scenario: the scenario every cell starts from.
        vary: key -> values, as :func:`platoon.sweep` (the last key varies fastest).
        task: ``"threshold"`` (the CLI's ``threshold --vary``: outcome, safe,
            unsafe, time_after_attack, front, rear), ``"verify"`` (outcome,
            property, stop, margin, ...) or ``"simulate"`` (the sweep's columns).
        client: a ``distributed.Client``; None starts a ``LocalCluster`` for the call.
        out: a directory: one Parquet file per chunk, and chunks already there are
            read back instead of run (a rerun after an interruption does only the rest).
        chunk_size: cells per Dask task (default: ``DEFAULT_CHUNK``, fewer for
            small grids so every worker gets work).
        threads: Rust threads per task (1 suits one worker process per core).
        progress: show Dask's progress bar while the chunks run.
        **options: the task's options: threshold: ``attack``, ``direction``,
            ``property``, ``eps``, ``max``, ``timeout``; verify: ``properties``
            (or ``property``), ``domain``, ``max_splits``, ``timeout``; simulate:
            ``stop_at_collision``.

    Returns:
        a pandas DataFrame, one row per cell in grid order: the varied keys, the
        task's columns, ``error`` and ``error_kind`` (None where the cell ran).
    """
    import pandas as pd

    opts = _options(task, options)
    keys, points = grid_points(vary)
    # The options and the first cell are checked here, once, before any task is sent.
    _platoon.cells(scenario, task, keys, [], opts, 1)
    n = len(points)
    own = None
    if client is None:
        from distributed import Client, LocalCluster

        own = Client(LocalCluster(processes=True, threads_per_worker=1, dashboard_address=":0"))
        client = own
    try:
        if chunk_size is None:
            workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
            chunk_size = max(1, min(DEFAULT_CHUNK, math.ceil(n / (4 * workers))))
        if out is not None:
            os.makedirs(out, exist_ok=True)
        frames: List[Any] = [None] * len(_chunks(n, chunk_size))
        pending = {}
        for i, r in enumerate(_chunks(n, chunk_size)):
            chunk = points[r.start : r.stop]
            path = None
            if out is not None:
                path = os.path.join(out, _chunk_name(scenario, task, opts, keys, chunk, i))
                if os.path.exists(path):
                    frames[i] = pd.read_parquet(path)
                    continue
            pending[i] = client.submit(run_chunk, scenario, task, keys, chunk, opts, threads, path, pure=False)
        if progress and pending:
            from distributed import progress as show

            show(list(pending.values()))
        for i, df in zip(pending, client.gather(list(pending.values()))):
            frames[i] = df
    finally:
        if own is not None:
            cluster = own.cluster
            own.close()
            cluster.close()
    if not frames:
        return pd.DataFrame(columns=list(keys))
    return pd.concat(frames, ignore_index=True)


__all__ = ["grid", "run_chunk", "TASKS", "DEFAULT_CHUNK"]
