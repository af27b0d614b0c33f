"""Pickling and copying of every public class: equal objects, and runs of
restored objects bit-identical to runs of the originals."""

from __future__ import annotations

import concurrent.futures
import copy
import inspect
import multiprocessing
import pickle
from collections.abc import Callable
from typing import Literal

import numpy as np
import pytest

import stewart
from stewart import reports


def _plant() -> stewart.Plant:
    return stewart.Plant.preset("davliakos2008")


def _stepped_pid() -> stewart.PidController:
    # a controller with running state (integral, last time) to carry over
    plant = _plant()
    c = stewart.PidController(plant, kd=0.01)
    m = plant.measure(plant.initial_state())
    home = plant.geometry.neutral
    for k in range(3):
        c.update(0.001 * k, stewart.Trajectory.step(home, "heave", 0.01, 0.0).sample(0.001 * k), m)
    return c


def _stepped_model_based() -> stewart.ModelBasedController:
    plant = _plant()
    c = stewart.ModelBasedController(plant, law="force-loop", mismatch=0.05, mismatch_seed=7)
    m = plant.measure(plant.initial_state())
    traj = stewart.Trajectory.paper(plant.geometry.neutral)
    for k in range(3):
        c.update(0.001 * k, traj.sample(0.001 * k), m)
    return c


# one instance of every public class; a class missing here fails test_every_class_is_listed
EXAMPLES: dict[type, Callable[[], object]] = {
    stewart.Pose: lambda: stewart.Pose.from_rpy([0.01, -0.02, 1.3], [0.1, 0.2, 0.3]),
    stewart.Geometry: lambda: stewart.Geometry.preset("bose", theta_s=0.2),
    stewart.FkSolution: lambda: stewart.Geometry.preset("davliakos2008").forward_kinematics_info(
        np.full(6, 1.5)
    ),
    stewart.Plant: lambda: stewart.Plant.preset("bose").ideal(),
    stewart.State: lambda: _plant().step(_plant().initial_state(), np.full(6, 0.01), 1e-4),
    stewart.StateRate: lambda: _plant().derivative(_plant().initial_state(), np.full(6, 0.01)),
    stewart.Measurement: lambda: _plant().measure(_plant().initial_state()),
    stewart.Trajectory: lambda: stewart.Trajectory.timed_poses(
        [0.0, 0.5, 1.0], [[0, 0, 1.2], [0, 0.01, 1.25], [0.02, 0, 1.3]], [[1, 0, 0, 0]] * 3
    ),
    stewart.DesiredMotion: lambda: stewart.Trajectory.paper(_plant().geometry.neutral).sample(0.37),
    stewart.ModelBasedController: _stepped_model_based,
    stewart.PidController: _stepped_pid,
    stewart.Command: lambda: _stepped_pid().update(
        0.01, stewart.Trajectory.hold(_plant().geometry.neutral).sample(0.01), _plant().measure(_plant().initial_state())
    ),
    stewart.Run: lambda: stewart.simulate(duration=0.05, mismatch=0.02, mismatch_seed=1),
    stewart.Report: lambda: stewart.Report({"a": {"b": [1.0, {"c": "d"}]}}),
    stewart.StewartError: lambda: stewart.StewartError("a failure"),
    stewart.ConvergenceError: lambda: stewart.ConvergenceError("no convergence"),
    stewart.SingularityError: lambda: stewart.SingularityError("singular"),
    stewart.LimitError: lambda: stewart.LimitError("a limit"),
    stewart.SimulationError: lambda: stewart.simulate_many([{"duration": 0.1, "length_noise": 0.5}])[0],
}


def _design() -> reports.DesignReport:
    return stewart.design(preset="davliakos2008", dt=0.01, one_direction=True)


def _bose_design() -> reports.DesignReport:
    return stewart.design(dt=0.05, one_direction=True)


def _friction_fit() -> reports.FrictionFit:
    speed = [-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2]
    return stewart.identify_friction(speed, [-200.0, -110.0, -60.0, -30.0, 40.0, 70.0, 120.0, 210.0])


# one of every kind of report (they hold numpy arrays, hence _same's recursion)
EXAMPLES.update(
    {
        reports.DesignReport: _design,
        reports.Check: lambda: _design().checks[0],
        reports.MotionPeaks: lambda: _design().motions.heave,
        reports.Motions: lambda: _design().motions,
        reports.NaturalFrequencies: lambda: _design().natural_frequencies,
        reports.DesignRun: lambda: _design().runs["heave+"],
        reports.BoseComparison: lambda: _bose_design().bose_comparison,
        reports.Candidate: lambda: _bose_design().theta_sweep[0],
        reports.SearchReport: lambda: stewart.design_search(
            theta_s_values_deg=[5.0, 10.0], height=[0.9], stroke=[0.35]
        ),
        reports.ValveFit: lambda: stewart.identify_valve([1e6, 2e6, 3e6], [2.0, 5.0, 10.0], [1e-4, 3e-4, 8e-4]),
        reports.FrictionFit: lambda: _friction_fit(),
        reports.FrictionSide: lambda: _friction_fit().extension,
    }
)


def _same(a: object, b: object) -> bool:
    if isinstance(a, BaseException):
        return type(a) is type(b) and a.args == b.args and a.__dict__ == b.__dict__
    if isinstance(a, dict):
        return (
            type(a) is type(b)
            and isinstance(b, dict)
            and list(a) == list(b)
            and all(_same(v, b[k]) for k, v in a.items())
        )
    if isinstance(a, list):
        return type(b) is list and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def test_every_class_is_listed() -> None:
    public = {obj for name in stewart.__all__ if inspect.isclass(obj := getattr(stewart, name))}
    assert public | set(reports.KINDS) == set(EXAMPLES)


@pytest.mark.parametrize("cls", list(EXAMPLES), ids=lambda c: c.__name__)
def test_round_trips(cls: type) -> None:
    obj = EXAMPLES[cls]()
    assert type(obj) is cls
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        restored = pickle.loads(pickle.dumps(obj, protocol=protocol))
        assert type(restored) is cls and _same(restored, obj)
    for made in (copy.copy(obj), copy.deepcopy(obj)):
        assert type(made) is cls and _same(made, obj)


def test_equality_sees_a_difference() -> None:
    # equality compares the parameters and state, so it can fail
    a, b = _stepped_pid(), stewart.PidController(_plant(), kd=0.01)
    assert a != b
    assert stewart.Plant.preset("bose") != stewart.Plant.preset("bose", theta_s=0.1)
    r = EXAMPLES[stewart.Run]()
    assert r != stewart.simulate(duration=0.05, mismatch=0.02, mismatch_seed=2)
    # another run of the same options is equal: the wall times are not compared
    assert r == stewart.simulate(duration=0.05, mismatch=0.02, mismatch_seed=1)


def test_restored_objects_simulate_bit_identically() -> None:
    plant = stewart.Plant.preset("davliakos2008")
    home = plant.geometry.neutral
    options: dict[str, object] = {"duration": 0.2}
    originals: list[dict[str, object]] = [
        {"controller": stewart.ModelBasedController(plant, mismatch=0.1, mismatch_seed=3)},
        {"controller": _stepped_pid()},
        {"scenario": stewart.Trajectory.sine(home, "roll", 0.02, 2.0)},
        {"scenario": stewart.Trajectory.timed_poses([0.0, 0.2], [home.position, home.position + 0.01], [[1, 0, 0, 0]] * 2)},
    ]
    for given in originals:
        restored = {k: pickle.loads(pickle.dumps(v)) for k, v in given.items()}
        a = stewart.simulate(**options, **given)  # type: ignore[arg-type]
        b = stewart.simulate(**options, **restored)  # type: ignore[arg-type]
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.pressures, b.pressures)
        assert a.summary()["rms_position_error_m"] == b.summary()["rms_position_error_m"]
    # a restored plant steps bit-identically
    state = plant.initial_state()
    again = pickle.loads(pickle.dumps(plant))
    s1 = plant.step(state, np.full(6, 0.02), 1e-4)
    s2 = again.step(pickle.loads(pickle.dumps(state)), np.full(6, 0.02), 1e-4)
    assert s1 == s2
    np.testing.assert_array_equal(s1.pressures, s2.pressures)


@pytest.mark.parametrize("integrator", ["rk4", "bs3"])
def test_a_restored_run_keeps_its_data(integrator: Literal["rk4", "bs3"]) -> None:
    run = stewart.simulate(duration=0.3, controller="pid", length_noise=1e-5, integrator=integrator)
    back = pickle.loads(pickle.dumps(run))
    for name in ("time", "position", "quaternion", "desired_quaternion", "orientation_error", "leg_forces",
                 "pressures", "valve_flows", "power", "saturated"):
        np.testing.assert_array_equal(getattr(back, name), getattr(run, name))
    # the integrator's counters too (steps, rejections, evaluations)
    assert back.summary() == run.summary() and back.summary()["derivative_evaluations"] > 0
    assert back.options() == run.options()
    assert back.final_state == run.final_state
    assert (back.duration, back.wall_time, len(back)) == (run.duration, run.wall_time, len(run))


def test_a_corrupt_state_names_the_class() -> None:
    with pytest.raises(ValueError, match="state: not the pickled state of a stewart.Plant"):
        stewart.Plant._from_state("{}")  # type: ignore[attr-defined]
    # the state is validated again: a non-positive mass is refused
    state = stewart.Plant.preset("bose").__reduce__()[1][0]
    bad = state.replace('"mass":', '"mass":-', 1)
    with pytest.raises(ValueError, match="mass"):
        stewart.Plant._from_state(bad)  # type: ignore[attr-defined]


def test_a_controller_keeps_its_model_errors() -> None:
    plant = _plant()
    errors = {"kinematic_mismatch": 0.05, "dynamic_mismatch": -0.02, "bulk_modulus_mismatch": 0.2,
              "dead_volume_mismatch": -0.1}  # fmt: skip
    c = stewart.ModelBasedController(plant, **errors)  # type: ignore[arg-type]
    for restored in [pickle.loads(pickle.dumps(c)), copy.deepcopy(c)]:
        assert restored == c
        assert restored.model_geometry == c.model_geometry != plant.geometry
        assert restored.model_mass == c.model_mass == pytest.approx(0.98 * 300.0)
        # each error is kept: the controller without any one of them is another
        for name in errors:
            fewer = {k: v for k, v in errors.items() if k != name}
            assert restored != stewart.ModelBasedController(plant, **fewer), name  # type: ignore[arg-type]
        desired = stewart.Trajectory.paper(plant.geometry.neutral).sample(0.0)
        m = plant.measure(plant.initial_state())
        assert restored.update(0.0, desired, m) == copy.deepcopy(c).update(0.0, desired, m)


def _simulate_restored(controller: stewart.ModelBasedController) -> stewart.Run:
    return stewart.simulate(duration=0.1, controller=controller)


def test_process_pool_round_trip() -> None:
    plant = stewart.Plant.preset("davliakos2008")
    controller = stewart.ModelBasedController(plant, mismatch=0.05, mismatch_seed=11)
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        remote = pool.submit(_simulate_restored, controller).result(timeout=120)
        echoed = pool.submit(copy.copy, plant).result(timeout=120)
    local = _simulate_restored(controller)
    assert echoed == plant
    np.testing.assert_array_equal(remote.position, local.position)
    np.testing.assert_array_equal(remote.currents, local.currents)


def _non_finite() -> tuple[stewart.State, stewart.StateRate]:
    """A diverged step's state (NaN) and a rate of a state beyond physics (NaN, ±inf)."""
    plant = _plant()
    hold = plant.holding_commands(plant.initial_state())
    diverged = plant.step(plant.initial_state(twist=[0.0, 0.0, 1e200, 0.0, 0.0, 0.0]), hold, 1e-4)
    rate = plant.derivative(plant.initial_state(twist=[0.0, 0.0, 1e308, 0.0, 0.0, 0.0]), hold)
    assert np.isnan(diverged.twist).all()
    assert np.isnan(rate.linear_acceleration).any() and np.isneginf(rate.linear_acceleration).any()
    assert np.isposinf(rate.pressure_rates).any()
    return diverged, rate


def _same_non_finite(a: stewart.State | stewart.StateRate, b: stewart.State | stewart.StateRate) -> None:
    names = ["twist", "pressures"] if isinstance(a, stewart.State) else ["linear_acceleration", "pressure_rates", "leg_forces"]
    for name in names:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))  # NaN where NaN, inf where inf
    assert a == b


def test_nan_and_inf_survive_pickling() -> None:
    for obj in _non_finite():
        for restored in [pickle.loads(pickle.dumps(obj)), copy.deepcopy(obj)]:
            _same_non_finite(obj, restored)


def test_nan_and_inf_cross_a_process_pool() -> None:
    objects: list[stewart.State | stewart.StateRate] = list(_non_finite())
    spawn = multiprocessing.get_context("spawn")
    with spawn.Pool(1) as pool:
        back = pool.map(copy.copy, objects)
    for obj, restored in zip(objects, back, strict=True):
        _same_non_finite(obj, restored)


def test_a_non_finite_marker_that_is_not_one_is_refused() -> None:
    diverged, _ = _non_finite()
    state = diverged.__reduce__()[1][0]
    assert '{"$f64":"NaN"}' in state
    with pytest.raises(ValueError, match=r"not the pickled state of a stewart.State: \$f64: \"nan\" is not NaN"):
        stewart.State._from_state(state.replace('"NaN"', '"nan"', 1))  # type: ignore[attr-defined]
