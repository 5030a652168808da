"""Parameter studies on a Dask cluster (``dask.distributed``).

:func:`study` computes the same table as :func:`nose_gear_shimmy.study`, spread over the
workers of a ``distributed.Client``: the cases are drawn (or read) once on the client,
split into chunks of consecutive cases, and each chunk is one task that calls
:func:`nose_gear_shimmy.study` on a worker, keeping its cases' numbers. Each task returns
its rows as ``shimmy study``'s CSV text; the texts are joined in case order and split
into columns as a local run's are. Every case is independent and computed by the same
code, so the table equals the local run's, and ``output="csv"`` equals ``shimmy study``'s
CSV byte for byte.

On one machine::

    from distributed import Client, LocalCluster
    from nose_gear_shimmy import distributed as ngd

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        table = ngd.study(client, vary={"sigma": (0.25, 0.35)}, samples=1000, seed=1)

On a cluster, connect the client to its scheduler instead (``Client("tcp://HOST:8786")``);
each worker needs the same Python packages: ``nose-gear-shimmy`` (this package's wheel),
``numpy`` and ``distributed`` (the client's version).

Needs ``distributed`` (``pip install distributed``); ``output="frame"`` needs pandas.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

from . import _case_rows, _check_output, _native, design_cases, table_from_csv
from . import study as _local_study

__all__ = ["study", "chunk_cases"]


def _rows(cases: Any, vary: Any, samples: Optional[int], design: Optional[str],
          seed: Optional[int]) -> Tuple[List[str], List[list]]:
    """Every case of the study as ``(columns, rows)``, drawn or read on the client."""
    if cases is None:
        if vary is None:
            raise ValueError("give the cases: cases=TABLE or FILE, or at least one vary range")
        table = design_cases(vary, samples=samples, design=design or "lhs", seed=0 if seed is None else seed)
        columns = list(table)
        return columns, [list(r) for r in zip(*(table[c].tolist() for c in columns))]
    given = [n for n, v in (("vary", vary), ("samples", samples), ("design", design), ("seed", seed)) if v is not None]
    if given:
        raise ValueError(f"cases cannot be combined with {', '.join(given)}: give a table or a design")
    if isinstance(cases, (str, os.PathLike)):
        columns, rows = _native.read_cases(os.fspath(cases))
        return list(columns), [list(r) for r in rows]
    return _case_rows(cases)


def _split(columns: List[str], rows: List[list], chunk_size: int) -> List[Tuple[int, Dict[str, list]]]:
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    chunks = []
    for start in range(0, len(rows), chunk_size):
        part = rows[start:start + chunk_size]
        chunks.append((start + 1, {c: [r[j] for r in part] for j, c in enumerate(columns)}))
    return chunks


def chunk_cases(
    cases: Any = None,
    *,
    vary: Any = None,
    samples: Optional[int] = None,
    design: Optional[str] = None,
    seed: Optional[int] = None,
    chunk_size: int = 100,
) -> List[Tuple[int, Dict[str, list]]]:
    """The cases of a study (a table, a CSV file or a design, as :func:`~nose_gear_shimmy.study`
    takes them) as chunks of at most ``chunk_size`` consecutive cases:
    ``[(first_case, {column: values}), ...]``, each chunk ready for
    ``study(chunk, first_case=first_case, ...)``."""
    columns, rows = _rows(cases, vary, samples, design, seed)
    return _split(columns, rows, chunk_size)


def _run_chunk(first_case: int, cases: Dict[str, list], options: Dict[str, Any]) -> str:
    """One task: the chunk's rows of the results table, as ``shimmy study``'s CSV text."""
    return _local_study(cases, first_case=first_case, output="csv", **options)


def join_csv(texts: Sequence[str]) -> str:
    """The CSV texts of consecutive chunks as one table (one header)."""
    if not texts:
        raise ValueError("no chunks to join")
    out = [texts[0]]
    for t in texts[1:]:
        out.append(t.split("\n", 1)[1] if "\n" in t else "")
    return "".join(out)


def study(
    client: Any,
    cases: Any = None,
    *,
    vary: Any = None,
    samples: Optional[int] = None,
    design: Optional[str] = None,
    seed: Optional[int] = None,
    chunk_size: Optional[int] = None,
    threads_per_task: int = 1,
    output: str = "dict",
    **options: Any,
):
    """:func:`nose_gear_shimmy.study` on the workers of a Dask ``client``.

    Args:
        client: a ``distributed.Client`` (of a ``LocalCluster`` or of a real cluster's
            scheduler).
        cases, vary, samples, design, seed: the cases, as :func:`~nose_gear_shimmy.study`
            takes them; a design is drawn on the client before any task runs.
        chunk_size: cases per task (default: about four tasks per worker thread, so
            that a slow chunk does not leave the others idle).
        threads_per_task: threads of each task's study (1: the workers' threads are the
            parallelism).
        output: ``"dict"``, ``"frame"`` or ``"csv"``.
        **options: the other keywords of :func:`~nose_gear_shimmy.study` (``tyre``,
            ``set``, ``compute``, ``amplitude_at``, ``speed_from``, ``speed_to``, ``load``).

    Returns:
        The table of the local run (the same columns, rows and numbers).
    """
    _check_output(output, ("dict", "frame", "csv"))
    for key in ("first_case", "threads", "output"):
        if key in options:
            raise TypeError(f"study() got an unexpected keyword argument '{key}'")
    columns, rows = _rows(cases, vary, samples, design, seed)
    if chunk_size is None:
        threads = max(1, sum(client.nthreads().values()))
        chunk_size = max(1, math.ceil(len(rows) / (4 * threads)))
    chunks = _split(columns, rows, chunk_size)
    task_options = dict(options, threads=threads_per_task)
    futures = [client.submit(_run_chunk, first, part, task_options, pure=False) for first, part in chunks]
    texts = client.gather(futures)
    return table_from_csv("study", join_csv(texts), output)
