"""`stewart.sweep`: many runs of varied options as one table."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from . import _stewart
from ._tables import require


def sweep(
    base: Mapping[str, Any] | None = None,
    *,
    grid: Mapping[str, Iterable[Any]] | None = None,
    samples: Sequence[Mapping[str, Any]] | None = None,
    executor: Any = None,
    threads: int | None = None,
    progress: bool = False,
) -> Any:
    """Run `base` (a dict of `simulate` options; None: the defaults) with
    varied options, through `simulate_many`, and tabulate the summaries.

    Give exactly one of `grid`, a dict of option name to the values it takes
    (every combination runs, the first name varying slowest, as
    `itertools.product`), or `samples`, a sequence of dicts of options (one
    run each, e.g. drawn at random). The varied options override `base`.
    `executor`, `threads` and `progress` are those of `simulate_many`: the
    runs are the same, bit for bit, wherever they run.

    Returns a pandas DataFrame with one row per run in the order of the
    runs: a column per varied option, then a column per key of `summary()`
    (NaN where a run failed or a metric is undefined), then `status` ("ok",
    or the class name of the exception that stopped the run) and `error`
    (its message, "" for "ok"). Needs pandas (`pip install
    'stewart[pandas]'`). A `grid` and `samples` both given or both missing,
    or an empty axis of `grid`, raise ValueError; an axis given as one
    string rather than a list of values raises TypeError.
    """
    pd = require("pandas", "pandas", "stewart.sweep()")
    if (grid is None) == (samples is None):
        raise ValueError("sweep: give exactly one of grid= or samples=")
    points: list[dict[str, Any]]
    if grid is not None:
        for name, values in grid.items():
            # a string is iterable, but as letters: one value is a list of one
            if isinstance(values, (str, bytes)):
                raise TypeError(f"grid: {name!r} takes a list of values, not a {type(values).__name__}; write [{values!r}]")
        axes = {name: list(values) for name, values in grid.items()}
        for name, values in axes.items():
            if not values:
                raise ValueError(f"grid: {name!r} has no values")
        points = [dict(zip(axes, combination)) for combination in itertools.product(*axes.values())]
        varied = list(axes)
    else:
        assert samples is not None
        points = [dict(s) for s in samples]
        varied = list(dict.fromkeys(k for p in points for k in p))
    common = dict(base or {})
    results = _stewart.simulate_many(
        [{**common, **p} for p in points], executor=executor, threads=threads, progress=progress
    )
    metrics: list[str] = []
    for r in results:
        if isinstance(r, _stewart.Run):
            metrics = list(r.summary())
            break
    if not metrics:
        metrics = list(_metric_names())
    rows = []
    for point, r in zip(points, results):
        row: dict[str, Any] = {name: point.get(name, common.get(name)) for name in varied}
        if isinstance(r, _stewart.Run):
            summary = r.summary()
            row.update({m: math.nan if summary.get(m) is None else summary[m] for m in metrics})
            row.update(status="ok", error="")
        else:
            row.update({m: math.nan for m in metrics})
            row.update(status=type(r).__name__, error=str(r))
        rows.append(row)
    return pd.DataFrame(rows, columns=[*varied, *metrics, "status", "error"])


def _metric_names() -> Iterable[str]:
    """The summary keys, from the shortest run there is (every run failed)."""
    return _stewart.simulate(duration=0.0001, dt=0.0001, record_rate=10000.0).summary().keys()
