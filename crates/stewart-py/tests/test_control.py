"""stewart.ModelBasedController, PidController, Command; a loop by hand equals simulate()."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stewart
from stewart import ModelBasedController, PidController, Plant, Trajectory


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant.preset("davliakos2008")


def test_model_based_defaults(plant: Plant) -> None:
    c = ModelBasedController(plant)
    assert (c.scheme, c.law, c.saturation) == ("oejf", "observer-force-loop", "qp")
    assert c.natural_frequency == pytest.approx(10 * math.pi) and c.damping == 1.0
    kp, kv = c.gains
    assert kp == pytest.approx((10 * math.pi) ** 2) and kv == pytest.approx(20 * math.pi)
    assert c.force_loop_bandwidth == 300.0
    assert c.model_geometry == plant.geometry
    assert c.model_mass == 300.0
    np.testing.assert_array_equal(c.model_inertia, np.diag([25.0, 25.0, 50.0]))
    assert 'ModelBasedController(scheme="oejf"' in repr(c)


def test_model_based_mismatch(plant: Plant) -> None:
    c = ModelBasedController(plant, mismatch=0.05)
    assert c.model_mass == pytest.approx(315.0)
    np.testing.assert_allclose(c.model_geometry.base_joints, 1.05 * plant.geometry.base_joints)
    r1 = ModelBasedController(plant, mismatch=0.05, mismatch_seed=1)
    r2 = ModelBasedController(plant, mismatch=0.05, mismatch_seed=1)
    r3 = ModelBasedController(plant, mismatch=0.05, mismatch_seed=2)
    assert r1.model_geometry == r2.model_geometry != r3.model_geometry
    assert abs(r1.model_mass - 300.0) <= 15.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scheme": "xy"}, 'scheme: is "xy"'),
        ({"law": "magic"}, 'law: is "magic"'),
        ({"saturation": "none"}, 'saturation: is "none"'),
        ({"natural_frequency": -1.0}, "natural_frequency"),
        ({"damping": math.nan}, "damping"),
        ({"force_loop_bandwidth": 0.0}, "force_loop_bandwidth"),
        ({"mismatch": -2.0}, "mismatch"),
        ({"mismatch": 1.5, "mismatch_seed": 3}, "mismatch"),
    ],
)
def test_model_based_errors(plant: Plant, kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ModelBasedController(plant, **kwargs)  # type: ignore[arg-type]


# the model errors one at a time and together, as the run options take them
MODEL_ERRORS: list[dict[str, float | int]] = [
    {"kinematic_mismatch": 0.05},
    {"dynamic_mismatch": 0.1},
    {"dynamic_mismatch": -0.05, "kinematic_mismatch": 0.05},
    {"bulk_modulus_mismatch": 0.2},
    {"dead_volume_mismatch": -0.2},
    {"kinematic_mismatch": 0.05, "mismatch_seed": 3},
    {"mismatch": 0.05, "mismatch_seed": 3, "bulk_modulus_mismatch": -0.1},
]


def test_model_error_kinds_apart(plant: Plant) -> None:
    kinematic = ModelBasedController(plant, kinematic_mismatch=0.05)
    assert kinematic.model_mass == 300.0
    np.testing.assert_allclose(kinematic.model_geometry.base_joints, 1.05 * plant.geometry.base_joints)
    np.testing.assert_allclose(kinematic.model_geometry.platform_joints, 1.05 * plant.geometry.platform_joints)
    dynamic = ModelBasedController(plant, dynamic_mismatch=0.05)
    assert dynamic.model_mass == pytest.approx(315.0) and dynamic.model_geometry == plant.geometry
    np.testing.assert_allclose(dynamic.model_inertia, 1.05 * np.diag([25.0, 25.0, 50.0]))
    # the hydraulic errors change the model, not its geometry or mass
    for hydraulic in [{"bulk_modulus_mismatch": 0.2}, {"dead_volume_mismatch": -0.2}]:
        c = ModelBasedController(plant, **hydraulic)  # type: ignore[arg-type]
        assert c.model_geometry == plant.geometry and c.model_mass == 300.0
        assert c != ModelBasedController(plant), hydraulic
    # `mismatch` is both kinds at once; None takes it
    for seed in [None, 4]:
        both = ModelBasedController(plant, mismatch=0.05, mismatch_seed=seed)
        apart = ModelBasedController(plant, dynamic_mismatch=0.05, kinematic_mismatch=0.05, mismatch_seed=seed)
        assert both == apart
        assert both == ModelBasedController(plant, mismatch=0.05, dynamic_mismatch=None, mismatch_seed=seed)
        assert both != kinematic and both != dynamic


@pytest.mark.parametrize("errors", MODEL_ERRORS)
def test_model_errors_are_those_of_a_run(plant: Plant, errors: dict[str, float | int]) -> None:
    """A controller built with the model errors commands what a run with
    those options does: the first update, and the whole run."""
    controller = ModelBasedController(plant, **errors)  # type: ignore[arg-type]
    exact = ModelBasedController(plant)
    trajectory = Trajectory.paper(plant.geometry.neutral)
    desired, measured = trajectory.sample(0.0), plant.measure(plant.initial_state())
    first = controller.update(0.0, desired, measured)
    assert not np.array_equal(first.currents, exact.update(0.0, desired, measured).currents), errors
    run = stewart.simulate(duration=0.02, **errors)  # type: ignore[arg-type]
    np.testing.assert_array_equal(first.currents, run.currents[0])
    np.testing.assert_array_equal(desired.pose.position - first.pose.position, run.estimated_position_error[0])
    # a fresh copy of the controller runs as the options do
    mine = stewart.simulate(duration=0.02, controller=ModelBasedController(plant, **errors))  # type: ignore[arg-type]
    np.testing.assert_array_equal(mine.currents, run.currents)
    np.testing.assert_array_equal(mine.estimated_position_error, run.estimated_position_error)
    np.testing.assert_array_equal(mine.position, run.position)


@pytest.mark.parametrize(
    ("errors", "name"),
    [
        ({"kinematic_mismatch": math.nan}, "kinematic_mismatch"),
        ({"kinematic_mismatch": -1.0}, "kinematic_mismatch"),
        ({"dynamic_mismatch": -1.5}, "dynamic_mismatch"),
        ({"dynamic_mismatch": math.inf}, "dynamic_mismatch"),
        ({"bulk_modulus_mismatch": -1.0}, "bulk_modulus_mismatch"),
        ({"dead_volume_mismatch": math.nan}, "dead_volume_mismatch"),
        ({"mismatch": math.nan}, "mismatch"),
        ({"mismatch": 0.05, "kinematic_mismatch": 0.0}, "mismatch"),
        ({"kinematic_mismatch": 1.0, "mismatch_seed": 2}, "kinematic_mismatch"),
        ({"dynamic_mismatch": -0.1, "mismatch_seed": 2}, "dynamic_mismatch"),
    ],
)
def test_bad_model_errors_are_refused_as_the_run_refuses_them(
    plant: Plant, errors: dict[str, float | int], name: str
) -> None:
    with pytest.raises(ValueError, match=f"^invalid {name} = ") as info:
        ModelBasedController(plant, **errors)  # type: ignore[arg-type]
    with pytest.raises(ValueError) as run:
        stewart.simulate(duration=0.01, **errors)  # type: ignore[arg-type]
    assert str(info.value) == str(run.value)


@pytest.mark.parametrize(
    ("errors", "message"),
    [
        ({"kinematic_mismatch": "0.05"}, "kinematic_mismatch: expected a number or None, got str"),
        ({"dynamic_mismatch": True}, "dynamic_mismatch: expected a number or None, got bool"),
        ({"mismatch_seed": 2.0}, "mismatch_seed: expected an integer or None, got float"),
        ({"bulk_modulus_mismatch": None}, "bulk_modulus_mismatch: expected a number, got None"),
        ({"dead_volume_mismatch": [0.1]}, "dead_volume_mismatch: expected a number, got list"),
    ],
)
def test_model_error_keywords_are_typed_as_the_run_options(
    plant: Plant, errors: dict[str, object], message: str
) -> None:
    """A keyword of the wrong type is the TypeError `simulate` gives for it,
    word for word (None is named where it is accepted)."""
    with pytest.raises(TypeError) as info:
        ModelBasedController(plant, **errors)  # type: ignore[arg-type]
    with pytest.raises(TypeError) as run:
        stewart.simulate(duration=0.01, **errors)  # type: ignore[arg-type]
    assert str(info.value) == str(run.value) == message


@pytest.mark.parametrize(
    ("errors", "name", "spoilt"),
    [
        ({"kinematic_mismatch": 1e6}, "kinematic_mismatch", "base_joints"),
        ({"mismatch": 1e306}, "mismatch", "mass"),
        ({"dynamic_mismatch": 1e306}, "dynamic_mismatch", "mass"),
        ({"bulk_modulus_mismatch": 1e300}, "bulk_modulus_mismatch", "bulk_modulus"),
    ],
)
def test_a_model_error_that_spoils_the_model_is_named(
    plant: Plant, errors: dict[str, float], name: str, spoilt: str
) -> None:
    """A model error so large that the model's own parameters leave their
    range is refused by its own name, saying which parameter it spoilt, by
    the controller as by a run; never a controller that commands NaN."""
    with pytest.raises(ValueError) as info:
        ModelBasedController(plant, **errors)  # type: ignore[arg-type]
    text = str(info.value)
    assert text.startswith(f"invalid {name} = ") and f"makes the controller's {spoilt}" in text, text
    with pytest.raises(ValueError) as run:
        stewart.simulate(duration=0.01, **errors)  # type: ignore[arg-type]
    assert str(run.value) == text


def test_model_based_needs_a_servovalve() -> None:
    with pytest.raises(ValueError, match="invalid valve = proportional"):
        ModelBasedController(Plant.preset("bose"))


def test_update_and_command(plant: Plant) -> None:
    c = ModelBasedController(plant, scheme="os")
    desired = Trajectory.hold(plant.geometry.neutral).sample(0.0)
    cmd = c.update(0.0, desired, plant.measure(plant.initial_state()))
    assert isinstance(cmd, stewart.Command)
    assert cmd.currents.shape == (6,) and cmd.forces.shape == (6,)
    # holding still: the forces carry the weight (plus friction at rest: none)
    np.testing.assert_allclose(cmd.forces, plant.static_leg_forces(plant.geometry.neutral), rtol=1e-6)
    assert not cmd.saturated
    assert cmd.pose == plant.geometry.neutral
    assert "Command(currents=" in repr(cmd)


def test_update_fk_failure(plant: Plant) -> None:
    c = ModelBasedController(plant)
    desired = Trajectory.hold(plant.geometry.neutral).sample(0.0)
    bad = stewart.Measurement(np.full(6, 0.05), np.zeros(6), plant.geometry.neutral)
    with pytest.raises(stewart.ConvergenceError) as info:
        c.update(0.0, desired, bad)
    assert info.value.iterations == 50
    c.reset(plant.geometry.neutral)


def test_pid(plant: Plant) -> None:
    p = PidController(plant)
    assert (p.kp, p.ki, p.kd, p.limit) == pytest.approx((1.0, 20.0, 0.0, 0.04))
    q = PidController(plant, kp=2.0, kd=0.1)
    assert (q.kp, q.ki, q.kd) == pytest.approx((2.0, 20.0, 0.1))
    desired = Trajectory.step(plant.geometry.neutral, "heave", 0.01, 0.0).sample(0.0)
    cmd = q.update(0.0, desired, plant.measure(plant.initial_state()))
    assert np.all(cmd.currents > 0) and np.all(np.isnan(cmd.forces))
    assert "PidController(kp=2.0" in repr(q)
    with pytest.raises(ValueError, match="pid.kp"):
        PidController(plant, kp=-1.0)


def test_loop_by_hand_equals_simulate(plant: Plant) -> None:
    """The paper's run for 50 ms, written with Plant.step and the controller, equals simulate()."""
    dt, every, steps = 1e-4, 10, 500
    trajectory = Trajectory.paper(plant.geometry.neutral)
    controller = ModelBasedController(plant)
    state = plant.initial_state()
    currents = np.zeros(6)
    for k in range(steps):
        t = k * dt
        if k % every == 0:
            currents = controller.update(t, trajectory.sample(t), plant.measure(state)).currents
        state = plant.step(state, currents, dt)
    run = stewart.simulate(duration=steps * dt)
    assert run.final_state.pose == state.pose
    np.testing.assert_array_equal(run.final_state.pressures, state.pressures)
    # the same controller object, passed to simulate, runs a fresh copy
    again = stewart.simulate(duration=steps * dt, controller=controller)
    assert again.final_state.pose == state.pose


@pytest.mark.parametrize(
    "option",
    [{"kinematic_mismatch": 0.2}, {"law": "paper"}, {"natural_frequency": 20.5}, {"mismatch_seed": 1}, {"pid_kp": 1.5}],
)
def test_the_replaced_controllers_options_are_refused_beside_an_object(
    plant: Plant, option: dict[str, object]
) -> None:
    """A controller object carries its own law, gains and model: an option
    that would configure the controller it replaces is refused (it would be
    recorded with the run but not used), for every kind of object."""
    (name, value), = option.items()
    objects: list[tuple[object, str]] = [
        (ModelBasedController(plant, kinematic_mismatch=0.05), "ModelBasedController object"),
        (stewart.PidController(plant), "PidController object"),
        (lambda t, l, v: np.zeros(6), "Python callable"),
    ]
    for controller, what in objects:
        with pytest.raises(ValueError) as info:
            stewart.simulate(duration=0.01, controller=controller, **option)  # type: ignore[arg-type]
        text = str(info.value)
        assert text.startswith(f"invalid {name} = {value}: configures the run's own controller, which the {what}"), text


def test_the_loops_options_stay_the_objects_to_use(plant: Plant) -> None:
    controller = ModelBasedController(plant, kinematic_mismatch=0.05)
    run = stewart.simulate(duration=0.02, controller=controller, control_rate=500, record_rate=100, length_noise=1e-6)
    assert len(run) == 3 and run.options()["kinematic_mismatch"] is None


def test_an_update_that_gives_non_finite_currents_is_refused(plant: Plant) -> None:
    """A measurement out of range (leg lengths of 1e308 m under JS) gives
    no NaN currents: the update raises, naming the measurement, as a run
    refuses a non-finite command."""
    home = plant.geometry.neutral
    desired = Trajectory.hold(home).sample(0.0)
    m = stewart.Measurement([1e308] * 6, [0.0] * 6, home)
    with pytest.raises(ValueError, match=r"^measurement: gives the valve command NaN for L1"):
        ModelBasedController(plant, scheme="js").update(0.0, desired, m)
