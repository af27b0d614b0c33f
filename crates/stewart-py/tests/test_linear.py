"""Plant.linearize, Plant.natural_frequencies and state_space: shapes, names,
independent finite differences in numpy, scipy's generalised eigensolver,
errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg  # type: ignore[import-untyped]

import stewart


def _rates(plant: stewart.Plant, state: stewart.State, commands: np.ndarray) -> np.ndarray:
    r = plant.derivative(state, commands)
    return np.concatenate([r.linear_acceleration, r.angular_acceleration, r.pressure_rates.ravel()])


@pytest.mark.parametrize("preset", ["davliakos2008", "bose"])
def test_linearize_matches_finite_differences_of_derivative(preset: str) -> None:
    plant = stewart.Plant.preset(preset)
    twist = np.array([0.003, -0.002, 0.004, 0.01, -0.02, 0.015])
    state = plant.initial_state(twist=twist)
    hold = plant.holding_commands(state)
    a, b, c, d = plant.linearize(state, hold, outputs=["pose", "leg_forces"])
    assert a.shape == (24, 24) and b.shape == (24, 6) and c.shape == (12, 24) and d.shape == (12, 6)
    states, inputs, outputs = plant.linear_names(["pose", "leg_forces"])
    assert len(states) == 24 and states[3] == "theta_x" and states[12] == "p1_1" and states[23] == "p2_6"
    assert inputs == [f"u{i}" for i in range(1, 7)] and outputs[-1] == "F6"
    # twist and pressure columns, perturbed through the public constructors at other steps
    base = state.pressures
    for j in range(6, 24):
        if j < 12:
            h = 3e-8
            up = plant.initial_state(state.pose, twist + h * np.eye(6)[j - 6], base)
            down = plant.initial_state(state.pose, twist - h * np.eye(6)[j - 6], base)
        else:
            h = 3.0
            dp = np.zeros(12)
            dp[j - 12] = h
            up = plant.initial_state(state.pose, twist, base + dp.reshape(6, 2))
            down = plant.initial_state(state.pose, twist, base - dp.reshape(6, 2))
        want = (_rates(plant, up, hold) - _rates(plant, down, hold)) / (2 * h)
        np.testing.assert_allclose(a[6:, j], want, rtol=0, atol=1e-5 * np.abs(want).max(), err_msg=states[j])
    # B: a command moves only its own leg's chambers
    for j in range(6):
        h = 1e-7 * (1.0 if preset == "davliakos2008" else 1e-2 / 1e-4)
        e = np.eye(6)[j] * h
        want = (_rates(plant, state, hold + e) - _rates(plant, state, hold - e)) / (2 * h)
        np.testing.assert_allclose(b[6:, j], want, rtol=0, atol=1e-5 * np.abs(want).max())


def test_outputs_accept_a_name_and_refuse_others() -> None:
    plant = stewart.Plant.preset("davliakos2008")
    state = plant.initial_state()
    hold = plant.holding_commands(state)
    _, _, c, _ = plant.linearize(state, hold, outputs="pressures")
    np.testing.assert_allclose(c[:, 12:], np.eye(12), atol=1e-8)
    _, _, c, _ = plant.linearize(state, hold)
    assert c.shape == (6, 24)
    np.testing.assert_allclose(c[:, :6], np.eye(6), atol=1e-9)
    with pytest.raises(ValueError, match="outputs"):
        plant.linearize(state, hold, outputs=["pose", "forces"])
    with pytest.raises(TypeError, match="outputs"):
        plant.linearize(state, hold, outputs=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="commands"):
        plant.linearize(state, [0.0] * 5)


@pytest.mark.parametrize("preset", ["davliakos2008", "bose"])
def test_natural_frequencies_solve_the_generalised_eigenproblem(preset: str) -> None:
    plant = stewart.Plant.preset(preset)
    g = plant.geometry
    pose = stewart.Pose.from_rpy(g.neutral.position + [0.02, -0.01, 0.03], [0.05, -0.03, 0.04])
    m = plant.natural_frequencies(pose)
    assert set(m) == {"frequencies_hz", "dominant", "dominant_share", "shapes", "leg_stiffness", "stiffness", "mass"}
    # K = Jᵀ diag(k) J, with k from the parameters and the leg lengths at the pose
    p = plant.parameters()
    s = plant.measure(plant.initial_state(pose)).lengths - p["min_length"]
    stroke, a1, a2, beta = p["stroke"], p["cap_area"], p["rod_area"], p["bulk_modulus"]
    v01, v02 = p["dead_volume_cap"], p["dead_volume_rod"]
    k = beta * (a1**2 / (v01 + a1 * s) + a2**2 / (v02 + a2 * (stroke - s)))
    np.testing.assert_allclose(m["leg_stiffness"], k, rtol=1e-12)
    j = g.jacobian(pose)
    np.testing.assert_allclose(m["stiffness"], j.T @ np.diag(k) @ j, rtol=1e-10, atol=1e-6)
    w2 = scipy.linalg.eigh(m["stiffness"], m["mass"], eigvals_only=True)
    np.testing.assert_allclose(m["frequencies_hz"], np.sqrt(w2) / (2 * math.pi), rtol=1e-9)
    # the undamped mechanical-hydraulic block of the linearisation at rest
    state = plant.initial_state(pose)
    a, _, _, _ = plant.linearize(state, plant.holding_commands(state))
    block = -(a[6:12, 0:6] + a[6:12, 12:24] @ a[12:24, 6:12])
    lin = np.sort(np.sqrt(np.linalg.eigvals(block).real) / (2 * math.pi))
    np.testing.assert_allclose(m["frequencies_hz"], lin, rtol=0.01)
    assert set(m["dominant"]) <= {"surge", "sway", "heave", "roll", "pitch", "yaw"}


def test_natural_frequencies_errors() -> None:
    plant = stewart.Plant.preset("davliakos2008")
    with pytest.raises(ValueError, match="actuation"):
        plant.ideal().natural_frequencies()
    with pytest.raises(ValueError, match="pose"):
        plant.natural_frequencies(stewart.Pose([0.0, 0.0, 5.0]))


def test_state_space_is_the_linear_model_with_names() -> None:
    control = pytest.importorskip("control")
    plant = stewart.Plant.preset("davliakos2008")
    state = plant.initial_state()
    hold = plant.holding_commands(state)
    sys = stewart.state_space(plant, state, hold, outputs=["leg_lengths"])
    assert isinstance(sys, control.StateSpace)
    a, b, c, d = plant.linearize(state, hold, outputs=["leg_lengths"])
    np.testing.assert_array_equal(sys.A, a)
    np.testing.assert_array_equal(sys.B, b)
    assert sys.state_labels[3] == "theta_x" and sys.output_labels == [f"l{i}" for i in range(1, 7)]
