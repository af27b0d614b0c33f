"""stewart.Plant, State, StateRate, Measurement: presets, parameters, states, rates, steps."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import stewart
from stewart import Plant, Pose


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant.preset("davliakos2008")


PARAMETER_KEYS = {
    "mass", "inertia", "cap_area", "rod_area", "supply_pressure", "tank_pressure", "bulk_modulus",
    "dead_volume_cap", "dead_volume_rod", "min_length", "stroke", "internal_leakage", "valve_k1",
    "valve_k01", "rated_current",
}  # fmt: skip


def test_presets(plant: Plant) -> None:
    assert plant.actuation == "hydraulic"
    assert plant.geometry == stewart.Geometry.preset("davliakos2008")
    assert plant == Plant.preset("davliakos2008")
    bose = Plant.preset("bose", theta_s=math.radians(12))
    assert bose.geometry == stewart.Geometry.preset("bose", theta_s=math.radians(12))
    assert bose != Plant.preset("bose")
    assert 'Plant(actuation="hydraulic", mass=300.0' in repr(plant)


@pytest.mark.parametrize(
    ("name", "theta_s", "match"),
    [("nope", None, "invalid preset = nope"), ("davliakos2008", 0.1, "theta_s"), ("bose", 2.0, "theta_s")],
)
def test_bad_preset(name: str, theta_s: float | None, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Plant.preset(name, theta_s=theta_s)


def test_parameters(plant: Plant) -> None:
    p = plant.parameters()
    assert PARAMETER_KEYS <= set(p)
    assert p["mass"] == 300.0 and isinstance(p["mass"], float)
    np.testing.assert_array_equal(p["inertia"], [25.0, 25.0, 50.0])
    assert p["inertia_matrix"].shape == (3, 3)
    assert p["base_joints"].shape == (6, 3) and p["platform_joints"].shape == (6, 3)
    np.testing.assert_array_equal(p["base_joints"], plant.geometry.base_joints)
    assert p["supply_pressure"] == 70e5 and p["tank_pressure"] == 1e5
    assert p["cap_area"] == pytest.approx(math.pi * 0.016**2)
    assert p["rated_current"] == 0.04 and p["valve_k1"] == 1.5e-5 and p["valve_k01"] == 5.13e-9
    assert p["min_length"] == 1.05 and p["stroke"] == 0.95
    for v in p.values():
        assert isinstance(v, (float, np.ndarray))
    bose = Plant.preset("bose").parameters()
    assert {"valve_cv", "valve_cl", "max_command", "dead_band"} <= set(bose)
    assert "rated_current" not in bose


def test_ideal_and_stable_step(plant: Plant) -> None:
    ideal = plant.ideal()
    assert ideal.actuation == "ideal" and ideal != plant
    assert ideal.ideal() == ideal
    assert 1e-5 < plant.max_stable_dt() < 1e-3
    assert ideal.max_stable_dt() >= plant.max_stable_dt()


def test_equilibrium_at_rest(plant: Plant) -> None:
    s = plant.initial_state()
    assert isinstance(s, stewart.State)
    assert s.pose == plant.geometry.neutral
    np.testing.assert_array_equal(s.twist, np.zeros(6))
    assert s.pressures.shape == (6, 2) and s.pressures.dtype == np.float64
    assert s.energy_in == 0.0
    i = plant.holding_commands(s)
    assert i.shape == (6,) and np.all((i < 0) & (i > -1e-3))  # docs/model.md §6.6: a small negative current
    rate = plant.derivative(s, i)
    assert isinstance(rate, stewart.StateRate)
    assert np.abs(rate.linear_acceleration).max() < 1e-9
    assert np.abs(rate.angular_acceleration).max() < 1e-9
    assert np.abs(rate.pressure_rates).max() < 1e-3
    # the static leg forces carry the weight
    np.testing.assert_allclose(rate.leg_forces, plant.static_leg_forces(s.pose), rtol=1e-9)
    np.testing.assert_allclose(rate.piston_forces, rate.leg_forces, rtol=1e-9)
    assert rate.leg_speeds.shape == (6,) and np.all(rate.leg_speeds == 0)
    np.testing.assert_allclose(rate.leg_lengths, plant.geometry.inverse_kinematics(s.pose))
    assert rate.valve_flows.shape == (6, 2)
    assert rate.supply_flow > 0 and rate.hydraulic_power == pytest.approx((70e5 - 1e5) * rate.supply_flow)
    np.testing.assert_array_equal(rate.applied_commands, i)
    assert rate.friction_forces.shape == (6,)
    assert "StateRate(" in repr(rate)


def test_state_with_twist_and_pressures(plant: Plant) -> None:
    pose = Pose([0.01, 0.0, 1.3])
    twist = [0.1, 0.0, 0.0, 0.0, 0.0, 0.2]
    s = plant.initial_state(pose, twist=twist)
    np.testing.assert_array_equal(s.twist, twist)
    np.testing.assert_array_equal(s.pressures, plant.initial_state(pose).pressures)
    p = np.full((6, 2), 30e5)
    s2 = plant.initial_state(pose, pressures=p)
    np.testing.assert_array_equal(s2.pressures, p)
    np.testing.assert_array_equal(s2.twist, np.zeros(6))
    r = plant.derivative(s, np.zeros(6))
    np.testing.assert_allclose(r.leg_speeds, plant.geometry.leg_rates(pose, twist), atol=1e-15)


def test_state_errors(plant: Plant) -> None:
    with pytest.raises(ValueError, match=r"twist: expected shape \(6,\), got \(5,\)"):
        plant.initial_state(twist=np.zeros(5))
    with pytest.raises(ValueError, match=r"pressures: expected shape \(6, 2\), got \(6,\)"):
        plant.initial_state(pressures=np.zeros(6))
    with pytest.raises(ValueError, match="pressures: element 3 is NaN"):
        plant.initial_state(pressures=np.array([[1e5, 1e5], [1e5, math.nan]] + [[1e5, 1e5]] * 4))
    with pytest.raises(ValueError, match="commands"):
        plant.derivative(plant.initial_state(), [0.0] * 3)
    with pytest.raises(ValueError, match="commands: element 0 is inf"):
        plant.step(plant.initial_state(), [math.inf] + [0.0] * 5, 1e-4)
    with pytest.raises(TypeError, match="commands: cannot be read as an array of floats"):
        plant.derivative(plant.initial_state(), {"a": 1})  # type: ignore[arg-type]
    # numpy would read these as floats by dropping or reinterpreting them
    class Tensor:
        """Another library's array: a dtype of its own, and numpy's protocol."""

        dtype = "complex64"

        def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
            return np.full(6, 1 + 2j, dtype=np.complex64)

    refused: list[Any] = [np.zeros(6, dtype=complex), np.ones(6, dtype=bool), [True] * 6, [1j] * 6, Tensor()]
    for values in [*refused, np.zeros(6, dtype="m8[s]")]:
        with pytest.raises(TypeError, match="commands: expected real numbers, got values of dtype"):
            plant.derivative(plant.initial_state(), values)
    taken: list[Any] = [np.zeros(6, dtype=np.float32), np.zeros(6, dtype=np.int64), np.zeros(6, dtype=object), [0] * 6]
    for values in taken:
        plant.derivative(plant.initial_state(), values)
    for dt in (0.0, -1e-4, math.nan, math.inf):
        with pytest.raises(ValueError, match="dt: is"):
            plant.step(plant.initial_state(), np.zeros(6), dt)


def test_step_is_rk4_and_holds_at_equilibrium(plant: Plant) -> None:
    s = plant.initial_state()
    i = plant.holding_commands(s)
    after = s
    for _ in range(100):
        after = plant.step(after, i, 1e-4)
    np.testing.assert_allclose(after.pose.position, s.pose.position, atol=1e-9)
    # an open valve moves the platform up; energy flows in
    moved = plant.step(s, np.full(6, 0.01), 1e-4)
    for _ in range(99):
        moved = plant.step(moved, np.full(6, 0.01), 1e-4)
    assert moved.pose.position[2] > s.pose.position[2] + 1e-5
    assert moved.twist[2] > 0 and moved.energy_in > 0
    assert "State(pose=Pose(" in repr(moved)


def test_ideal_at_rest_forces(plant: Plant) -> None:
    ideal = plant.ideal()
    s = ideal.initial_state()
    f = ideal.static_leg_forces(s.pose)
    # a closed valve (the holding current -K01/K1) at rest delivers the commanded force: the platform hovers
    hold = ideal.holding_commands(s)
    np.testing.assert_allclose(hold, -5.13e-9 / 1.5e-5)
    r = ideal.derivative(s, hold, at_rest_forces=f)
    assert np.abs(r.linear_acceleration).max() < 1e-9
    # without it, the stall force of the extending branch pushes up; so does an open valve
    assert ideal.derivative(s, hold).linear_acceleration[2] > 1.0
    assert ideal.derivative(s, np.zeros(6), at_rest_forces=f).linear_acceleration[2] > 1.0
    with pytest.raises(ValueError, match="at_rest_forces"):
        ideal.derivative(s, np.zeros(6), at_rest_forces=[1.0])


def test_static_leg_forces_singular(plant: Plant) -> None:
    # every platform joint on its base joint's vertical: a flat, singular pose
    with pytest.raises(ValueError, match="pose: is singular"):
        plant.static_leg_forces(Pose([0.0, 0.0, 0.0]))


def test_measure(plant: Plant) -> None:
    s = plant.initial_state(Pose([0.0, 0.02, 1.3]), twist=[0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    m = plant.measure(s)
    assert isinstance(m, stewart.Measurement)
    np.testing.assert_array_equal(m.lengths, plant.geometry.inverse_kinematics(s.pose))
    np.testing.assert_allclose(m.speeds, plant.geometry.leg_rates(s.pose, s.twist), atol=1e-15)
    assert m.pose == s.pose
    np.testing.assert_array_equal(m.twist, s.twist)
    np.testing.assert_array_equal(m.pressures, s.pressures)
    built = stewart.Measurement(m.lengths, m.speeds, m.pose)
    np.testing.assert_array_equal(built.twist, np.zeros(6))
    np.testing.assert_array_equal(built.pressures, np.zeros((6, 2)))
    assert "Measurement(lengths=" in repr(built)
    with pytest.raises(ValueError, match="speeds"):
        stewart.Measurement(m.lengths, [0.0], m.pose)
