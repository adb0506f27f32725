"""Sweeps and Monte-Carlo ensembles on Dask: local cores by default, a cluster when given.

An ensemble is a table of rows (dicts of parameters, each with a unique ``key``) and one
picklable top-level task function ``task(**row) -> dict``. Every finished row is written
atomically to ``<out_dir>/rows/<key>.json`` as soon as it completes, so a killed sweep resumes
where it stopped: rows already on disk are read, not run again.

Scheduling is Dask's (``distributed.LocalCluster`` on this machine, or ``Client(address)``);
``scheduler="serial"`` runs in this process, for tests and debugging. Start a cluster's workers
with one thread each (``dask worker ADDRESS --nthreads 1``, as the local cluster does): a task
is one simulation whose kernels already use ``threads_per_task`` numba threads, and numba's
``workqueue`` layer (the fallback where OpenMP is missing) refuses parallel kernels launched
from two Python threads of one process at once. Local workers are spawned processes: GNU
OpenMP, the engine's threading layer, does not survive a fork after a parallel region.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Callable

import pandas as pd

from rockfill.errors import InputError
from rockfill.report.output import to_jsonable, write_json

_KEY = re.compile(r"^[A-Za-z0-9_.=-]+$")


def _run_row(task: Callable, row: dict, threads: int) -> dict:
    # each worker runs one task at a time; numba kernels then use `threads` threads, no oversubscription
    try:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    except ImportError:  # pragma: no cover
        pass
    params = {k: v for k, v in row.items() if k != "key"}
    result = task(**params)
    if not isinstance(result, dict):
        raise TypeError(f"ensemble task must return a dict, got {type(result).__name__}")
    return result


def _check_rows(rows: list[dict]) -> None:
    seen = set()
    for i, row in enumerate(rows, start=1):
        key = row.get("key")
        if key is None or not _KEY.match(str(key)):
            raise InputError("each row needs a 'key' of letters, digits, '_', '-', '.', '='",
                             source="ensemble", row=i, field="key", value=key)
        if key in seen:
            raise InputError("duplicate key", source="ensemble", row=i, field="key", value=key)
        seen.add(key)


def run_ensemble(task: Callable, rows: list[dict], *, out_dir=None, scheduler: str | None = None,
                 n_workers: int | None = None, threads_per_task: int = 1, progress: bool = True,
                 description: str = "ensemble") -> pd.DataFrame:
    """Run ``task(**row)`` for every row and return one table: the row's parameters + its results.

    Parameters
    ----------
    task : callable
        Top-level (picklable) function returning a dict of JSON-able results.
    rows : list of dict
        Parameters of each run; each needs a unique string ``key`` (used as the file name).
    out_dir : path, optional
        Where finished rows are written (``rows/<key>.json``) and read back on a rerun.
    scheduler : str, optional
        ``None`` → a local Dask cluster with ``n_workers`` processes (default: all cores);
        ``"serial"`` → in this process; any other string → the address of a Dask scheduler
        (``tcp://host:8786``).
    n_workers : int, optional
        Local worker processes (default ``os.cpu_count()``).
    threads_per_task : int
        Numba threads inside each task.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    DataFrame
        One row per input row, in input order, with a ``key`` column.
    """
    from tqdm.auto import tqdm

    _check_rows(rows)
    done: dict[str, dict] = {}
    rows_dir = None
    if out_dir is not None:
        rows_dir = Path(out_dir) / "rows"
        rows_dir.mkdir(parents=True, exist_ok=True)
        for row in rows:
            p = rows_dir / f"{row['key']}.json"
            if p.exists():
                try:
                    done[row["key"]] = json.loads(p.read_text())["result"]
                except (json.JSONDecodeError, KeyError):
                    p.unlink()  # unreadable leftovers are recomputed

    todo = [r for r in rows if r["key"] not in done]

    def finish(row, result):
        done[row["key"]] = to_jsonable(result)
        if rows_dir is not None:
            write_json(rows_dir / f"{row['key']}.json", {"params": row, "result": result})

    bar = tqdm(total=len(rows), initial=len(rows) - len(todo), desc=description, disable=not progress)
    try:
        if todo and scheduler == "serial":
            for row in todo:
                finish(row, _run_row(task, row, threads_per_task))
                bar.update()
        elif todo:
            from distributed import Client, LocalCluster, as_completed

            cluster = None
            if scheduler is None:
                # a random port for the scheduler's HTTP server: with None it still binds 8787,
                # and a second sweep on the machine then warns that the port is in use
                cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                                       processes=True, dashboard_address=":0")
                client = Client(cluster)
            else:
                client = Client(scheduler)
            try:
                futures = {client.submit(_run_row, task, row, threads_per_task, pure=False): row for row in todo}
                for fut in as_completed(futures):
                    finish(futures[fut], fut.result())
                    bar.update()
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    finally:
        bar.close()

    table = []
    for row in rows:
        rec = dict(row)
        rec.update(done[row["key"]])
        table.append(rec)
    return pd.DataFrame(table)
