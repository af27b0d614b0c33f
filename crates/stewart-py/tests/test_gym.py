"""stewart.gym.StewartEnv: the Gymnasium contract, seeding, and its steps
against the same physics through the Plant API."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stewart
from stewart.gym import StewartEnv


def test_check_env_passes() -> None:
    env = StewartEnv({"duration": 0.05, "length_noise": 1e-5})
    check_env(env, skip_render_check=True)


def test_an_episode_is_the_scenario_duration() -> None:
    env = StewartEnv({"duration": 0.05, "scenario": "heave"})
    obs, info = env.reset(seed=1)
    assert obs.shape == (30,) and obs.dtype == np.float64 and info["time"] == 0.0
    assert env.control_period == pytest.approx(1e-3)
    steps, truncated, terminated = 0, False, False
    while not (truncated or terminated):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        steps += 1
        assert np.isfinite(reward) and reward <= 0.0
    assert (steps, truncated, terminated) == (50, True, False)
    assert info["time"] == pytest.approx(0.05)


def test_steps_match_the_plant_stepped_by_hand() -> None:
    # the same RK4 steps, sensors and errors through the public Plant API
    plant = stewart.Plant.preset("davliakos2008")
    home = plant.geometry.neutral
    traj = stewart.Trajectory.paper(home)
    env = StewartEnv({"duration": 0.02})
    obs, _ = env.reset(seed=0)
    state = plant.initial_state()
    np.testing.assert_array_equal(obs[:6], plant.geometry.inverse_kinematics(home))
    np.testing.assert_array_equal(obs[12:24], state.pressures.ravel())
    rng = np.random.default_rng(3)
    for k in range(5):
        action = rng.uniform(-0.5, 0.5, 6)
        energy = state.energy_in
        for _ in range(10):
            state = plant.step(state, action * 0.040, 1e-4)
        obs, reward, _, _, info = env.step(action)
        m = plant.measure(state)
        np.testing.assert_array_equal(obs[:6], m.lengths)
        np.testing.assert_array_equal(obs[6:12], m.speeds)
        np.testing.assert_array_equal(obs[12:24], state.pressures.ravel())
        desired = traj.sample(0.001 * (k + 1))
        e_p = desired.pose.position - state.pose.position
        np.testing.assert_allclose(obs[24:27], e_p, rtol=0, atol=1e-15)
        assert info["power_w"] == pytest.approx((state.energy_in - energy) / 1e-3, rel=1e-12)
        expected = -(100.0 * np.linalg.norm(e_p) + 10.0 * np.linalg.norm(obs[27:30]) + 1e-4 * info["power_w"])
        assert reward == pytest.approx(expected, rel=1e-12)


def test_seeded_noise() -> None:
    def rollout(seed: int) -> np.ndarray:
        env = StewartEnv({"duration": 0.01, "length_noise": 1e-4})
        out = [env.reset(seed=seed)[0]]
        for _ in range(5):
            out.append(env.step(np.full(6, 0.1))[0])
        return np.array(out)

    np.testing.assert_array_equal(rollout(7), rollout(7))
    assert not np.array_equal(rollout(7)[:, :6], rollout(8)[:, :6])


def test_bad_options() -> None:
    with pytest.raises(ValueError, match="control_rate"):
        StewartEnv({"control_rate": "continuous"})
    with pytest.raises(ValueError, match="unknown option 'duraton'"):
        StewartEnv({"duraton": 1.0})


def test_missing_gymnasium_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    monkeypatch.delitem(sys.modules, "stewart.gym")
    with pytest.raises(ImportError, match=r"pip install 'stewart\[gym\]'"):
        import stewart.gym  # noqa: F401


def test_check_env_passes_with_force_actions() -> None:
    env = StewartEnv({"duration": 0.05, "length_noise": 1e-5}, action="forces")
    check_env(env, skip_render_check=True)


def test_force_steps_are_the_inner_loop_stepped_by_hand() -> None:
    # the same inner loop (ModelBasedController.follow_forces, the run's
    # default law), RK4 steps and sensors through the public API, bit for bit
    plant = stewart.Plant.preset("davliakos2008")
    controller = stewart.ModelBasedController(plant)
    env = StewartEnv({"duration": 0.02}, action="forces")
    assert env.action == "forces" and env.force_range is not None
    # -1 and 1 are the stall forces of the controller's model
    p = plant.parameters()
    low, high = env.force_range
    assert low == pytest.approx(p["cap_area"] * p["tank_pressure"] - p["rod_area"] * p["supply_pressure"], rel=1e-12)
    assert high == pytest.approx(p["cap_area"] * p["supply_pressure"] - p["rod_area"] * p["tank_pressure"], rel=1e-12)
    obs, _ = env.reset(seed=0)
    state = plant.initial_state()
    rng = np.random.default_rng(5)
    hold = plant.static_leg_forces(plant.geometry.neutral)
    for k in range(5):
        action = (hold + rng.uniform(-200.0, 200.0, 6) - 0.5 * (high + low)) / (0.5 * (high - low))
        forces = 0.5 * (high + low) + 0.5 * (high - low) * action
        # the episode's clock: whole RK4 steps of 1e-4 s
        command = controller.follow_forces((10 * k) * 1e-4, forces, plant.measure(state))
        np.testing.assert_array_equal(command.forces, forces)
        assert not command.saturated
        for _ in range(10):
            state = plant.step(state, command.currents, 1e-4)
        obs, _, _, _, _ = env.step(action)
        np.testing.assert_array_equal(obs[:6], plant.measure(state).lengths)
        np.testing.assert_array_equal(obs[12:24], state.pressures.ravel())


def _heave_after(env: StewartEnv, forces: np.ndarray, steps: int) -> float:
    """The platform's rise [m] after holding piston forces `forces` for `steps` periods."""
    assert env.force_range is not None
    low, high = env.force_range
    env.reset(seed=0)
    action = (forces - 0.5 * (high + low)) / (0.5 * (high - low))
    for _ in range(steps):
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
    # the position error is p_des − p, and the desired pose of a zero step is neutral
    return float(-obs[26])


def test_force_actions_move_the_platform_as_the_forces_say() -> None:
    # holding the static leg forces keeps the platform where it is; more
    # force than the weight and the legs' breakaway friction (245 N out,
    # 210 N in) lifts it, less lowers it: the inner loop tracks force from
    # leg lengths alone, through its pressure observer
    plant = stewart.Plant.preset("davliakos2008")
    hold = plant.static_leg_forces(plant.geometry.neutral)
    env = StewartEnv({"duration": 0.2, "scenario": "step", "step_size": 0.0, "axis": "heave"}, action="forces")
    still = _heave_after(env, hold, 100)
    up = _heave_after(env, hold + 400.0, 100)
    down = _heave_after(env, hold - 400.0, 100)
    assert abs(still) < 1e-4, still
    # at most the 2400 N extra lift on the 300 kg platform, with no friction:
    # 8 m/s² for 0.1 s is 40 mm
    assert 1e-3 < up < 0.04 and -0.04 < down < -1e-3, (up, down)


def test_force_actions_need_a_servovalve_plant() -> None:
    with pytest.raises(ValueError, match="valve"):
        StewartEnv({"preset": "bose", "duration": 0.05}, action="forces")
    with pytest.raises(ValueError, match="action"):
        StewartEnv({"duration": 0.05}, action="torques")  # type: ignore[arg-type]
