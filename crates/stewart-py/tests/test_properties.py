"""Property tests (Hypothesis) of the whole public surface: any argument of any
public function, constructor and method gives a result or an ordinary Python
exception (TypeError, ValueError, OSError, a stewart error) — never a Rust
panic (``pyo3_runtime.PanicException``), never the binding's "internal error".

Each target draws hostile values (None, NaN, infinities, huge and negative
numbers, bools, wrong-length sequences, arrays of the wrong shape, text) and
the right objects (a plant, a state, a pose, ...) for every parameter of its
signature. Examples per target: ``EXAMPLES`` (``SLOW_EXAMPLES`` for calls
that simulate or size a platform) in the test command, more with
``STEWART_SOAK=1`` (docs/reliability.md), or ``STEWART_EXAMPLES``.
"""

from __future__ import annotations

import inspect
import os
import pathlib
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import stewart

SOAK = os.environ.get("STEWART_SOAK") == "1"
# STEWART_EXAMPLES=N sets the count of every target (a medium soak)
# (Hypothesis spends about a millisecond per example: 10**4 per target is a
# soak of about half an hour for the whole surface)
EXAMPLES = int(os.environ.get("STEWART_EXAMPLES", 10_000 if SOAK else 40))
# calls that simulate or size a platform take up to a second each
SLOW_EXAMPLES = int(os.environ.get("STEWART_EXAMPLES", 200 if SOAK else 8))

PLANT = stewart.Plant.preset("davliakos2008")
GEOMETRY = stewart.Geometry.preset("davliakos2008")
STATE = PLANT.initial_state()
NEUTRAL = STATE.pose
TRAJECTORY = stewart.Trajectory.paper(NEUTRAL)
MEASUREMENT = PLANT.measure(STATE)
DESIRED = TRAJECTORY.sample(0.0)

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e308, float("nan"), float("inf"), -float("inf")]),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(min_value=-2.0, max_value=2.0),
)
texts = st.one_of(
    st.sampled_from(
        ["davliakos2008", "bose", "paper", "heave", "roll", "yaw", "zzz", "continuous", "oejf", "js", "os", "qp",
         "clip", "", "1", "nan", "csv:/nonexistent.csv"]
    ),
    st.text(max_size=20),
)


def arrays(*shapes: tuple[int, ...]) -> st.SearchStrategy[Any]:
    return st.sampled_from(shapes).flatmap(
        lambda shape: st.lists(numbers, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))).map(
            lambda v: np.array(v, dtype=float).reshape(shape) if all(isinstance(x, float) for x in v) else v
        )
    )


objects = st.sampled_from([PLANT, GEOMETRY, STATE, NEUTRAL, TRAJECTORY, MEASUREMENT, DESIRED])
hostile = st.one_of(
    st.none(),
    st.booleans(),
    numbers,
    texts,
    objects,
    arrays((3,), (4,), (6,), (2, 6), (6, 2), (0,), (7,), (1, 6)),
    st.lists(numbers, max_size=7),
    st.dictionaries(texts, numbers, max_size=3),
)


def call(target: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
    """Call ``target``; only ordinary exceptions may come out."""
    try:
        target(*args, **kwargs)
    except Exception as e:
        assert "internal error" not in str(e), f"{target.__qualname__}{args, kwargs}: {e!r}"
        assert len(str(e)) < 5000, f"{target.__qualname__}: a message of {len(str(e))} characters"
    except BaseException as e:
        # PanicException derives from BaseException, not Exception
        pytest.fail(f"{target.__qualname__}{args, kwargs} raised {type(e).__name__}: {e}")


def parameters(target: Callable[..., Any]) -> list[str]:
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    return [
        p.name
        for p in sig.parameters.values()
        if p.name != "self" and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    ]


def positional_targets() -> list[tuple[str, Callable[..., Any]]]:
    """Every public constructor, static method and method with a signature
    (the ``**options`` functions are drawn from their option tables below)."""
    bound = {
        stewart.Plant: PLANT,
        stewart.Geometry: GEOMETRY,
        stewart.Pose: NEUTRAL,
        stewart.Trajectory: TRAJECTORY,
        stewart.ModelBasedController: stewart.ModelBasedController(PLANT),
        stewart.PidController: stewart.PidController(PLANT),
    }
    out: list[tuple[str, Callable[..., Any]]] = []
    for name in sorted(dir(stewart)):
        obj = getattr(stewart, name)
        if not isinstance(obj, type) or issubclass(obj, BaseException):
            continue
        if parameters(obj):
            out.append((name, obj))
        for m in sorted(vars(obj)):
            if m.startswith("_"):
                continue
            raw = inspect.getattr_static(obj, m)
            if isinstance(raw, staticmethod):
                out.append((f"{name}.{m}", getattr(obj, m)))
            elif callable(raw) and obj in bound:
                out.append((f"{name}.{m}", getattr(bound[obj], m)))
    return out


POSITIONAL = positional_targets()


@pytest.mark.parametrize(("name", "target"), POSITIONAL, ids=[n for n, _ in POSITIONAL])
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_arguments_of_a_method_raise_no_panic(name: str, target: Callable[..., Any], data: st.DataObject) -> None:
    names = parameters(target)
    # each parameter hostile, or left out when it has a default (drawn per call)
    kwargs = {n: data.draw(hostile, label=n) for n in names if data.draw(st.booleans(), label=f"give {n}")}
    call(target, **kwargs)


def option_values(function: str) -> st.SearchStrategy[dict[str, Any]]:
    """Keyword options of ``function``: each of its table's options with a
    value of its type near the default, or hostile, plus unknown names."""
    table = stewart.option_table(function)

    def value(o: dict[str, Any]) -> st.SearchStrategy[Any]:
        kind = o["type"]
        if isinstance(kind, list):
            own: st.SearchStrategy[Any] = st.sampled_from(kind)
        elif kind == "float":
            default = float(o["default"]) if o["default"] not in ("none", "") else 1.0
            own = st.floats(min_value=0.5, max_value=1.5).map(lambda f: f * default)
        elif kind == "int":
            own = st.integers(min_value=0, max_value=2**64 - 1)
        elif kind == "bool":
            own = st.booleans()
        else:
            own = texts
        return st.one_of(own, own, own, hostile)

    options = st.fixed_dictionaries({}, optional={o["name"]: value(o) for o in table})
    return st.tuples(options, st.dictionaries(st.sampled_from(["durations", "x", ""]), numbers, max_size=1)).map(
        lambda t: {**t[0], **t[1]}
    )


def brief(options: dict[str, Any], steps_key: str = "dt", default_dt: float = 1e-4) -> dict[str, Any]:
    """The options with a valid ``duration`` capped at 2000 steps, so a case stays fast."""
    dt = options.get(steps_key, default_dt)
    duration = options.get("duration", 10.0)
    if isinstance(dt, float) and isinstance(duration, float) and dt > 0 and 0 < duration and duration / dt > 2000:
        options["duration"] = 2000 * dt
    return options


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(options=option_values("simulate"))
def test_any_simulate_options_raise_no_panic(options: dict[str, Any]) -> None:
    call(stewart.simulate, **brief(options))


@settings(max_examples=SLOW_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(runs=st.lists(option_values("simulate"), max_size=3), threads=st.one_of(st.none(), numbers))
def test_any_batch_raises_no_panic(runs: list[dict[str, Any]], threads: Any) -> None:
    call(stewart.simulate_many, [brief(r) for r in runs], threads=threads)


@pytest.mark.parametrize("function", ["design", "design_search"])
@settings(max_examples=SLOW_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_design_options_raise_no_panic(function: str, data: st.DataObject) -> None:
    options = data.draw(option_values(function))
    # a fine sample step makes a valid call take seconds; hostile values stay
    if isinstance(options.get("dt"), float) and 0 < options["dt"] < 1e-3:
        options["dt"] = 1e-3
    call(getattr(stewart, function), **options)


@pytest.mark.parametrize("function", ["identify_valve", "identify_friction"])
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_identification_data_raise_no_panic(function: str, data: st.DataObject) -> None:
    columns = parameters(getattr(stewart, function))
    n = data.draw(st.integers(min_value=0, max_value=12))
    column = st.one_of(st.lists(numbers, min_size=n, max_size=n), hostile)
    args = [data.draw(column, label=c) for c in columns]
    call(getattr(stewart, function), *args, **data.draw(option_values(function)))


@pytest.mark.parametrize("function", ["identify_valve_csv", "identify_friction_csv"])
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=st.text(max_size=200), data=st.data())
def test_any_identification_file_raises_no_panic(
    function: str, text: str, data: st.DataObject, tmp_path_factory: pytest.TempPathFactory
) -> None:
    path = tmp_path_factory.mktemp("csv") / "data.csv"
    path.write_text(text, encoding="utf-8")
    where = data.draw(st.sampled_from([str(path), path, str(path.parent), "/nonexistent.csv", 3]))
    call(getattr(stewart, function), where, **data.draw(option_values(function.removesuffix("_csv"))))


@settings(max_examples=SLOW_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_writing_a_run_anywhere_raises_no_panic(data: st.DataObject, tmp_path_factory: pytest.TempPathFactory) -> None:
    run = stewart.simulate(duration=0.01)
    tmp = tmp_path_factory.mktemp("out")
    choices: list[Any] = [tmp / "run.mcap", str(tmp / "run.mcap"), tmp, tmp / "missing" / "run.mcap", None, 3]
    target = data.draw(st.sampled_from(choices))
    call(run.write_mcap, target)
    # nothing but the chosen file is ever written
    written = sorted(p.name for p in pathlib.Path(tmp).rglob("*"))
    assert written in ([], ["run.mcap"]), written
