"""stewart.Trajectory and DesiredMotion: the desired-motion sources."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stewart
from stewart import Pose, Trajectory

HOME = Pose([0.0, 0.0, 1.26])


def test_paper() -> None:
    t = Trajectory.paper(HOME)
    m = t.sample(0.0)
    assert isinstance(m, stewart.DesiredMotion)
    # docs/model.md §9: at t = 0, 0.1 m in y and 10° about z
    np.testing.assert_allclose(m.pose.position, [0.0, 0.1, 1.26], atol=1e-15)
    np.testing.assert_allclose(m.pose.to_euler_zyz(), [math.radians(10), 0.0, 0.0], atol=1e-12)
    w = 2 * math.pi * 0.6
    np.testing.assert_allclose(m.twist[:3], [0.2 * w, 0.0, 0.1 * w], atol=1e-12)
    assert m.twist.shape == (6,) and m.linear_acceleration.shape == (3,) and m.angular_acceleration.shape == (3,)
    # derivatives against differences of the poses
    h = 1e-6
    a, b = t.sample(0.7 - h), t.sample(0.7 + h)
    np.testing.assert_allclose((b.pose.position - a.pose.position) / (2 * h), t.sample(0.7).twist[:3], atol=1e-6)
    np.testing.assert_allclose((b.twist[:3] - a.twist[:3]) / (2 * h), t.sample(0.7).linear_acceleration, atol=1e-5)
    assert repr(t) == "Trajectory(paper)"
    assert "DesiredMotion(pose=Pose(" in repr(m)


def test_basic_step_sine_hold() -> None:
    heave = Trajectory.basic(HOME, "heave")
    np.testing.assert_allclose(heave.sample(10.0).pose.position, [0.0, 0.0, 1.41], atol=1e-12)
    assert heave.sample(0.05).linear_acceleration[2] == pytest.approx(3.0)
    yaw = Trajectory.basic(HOME, "yaw", start=1.0)
    assert yaw.sample(0.5).pose == HOME
    np.testing.assert_allclose(yaw.sample(10.0).pose.to_euler_zyz(), [math.radians(10), 0, 0], atol=1e-12)
    step = Trajectory.step(HOME, "surge", 0.05, 0.5)
    assert step.sample(0.49).pose == HOME
    np.testing.assert_allclose(step.sample(0.5).pose.position, [0.05, 0.0, 1.26])
    sine = Trajectory.sine(HOME, "sway", 0.02, 1.0)
    assert sine.sample(0.25).pose.position[1] == pytest.approx(0.02)
    assert sine.sample(0.0).twist[1] == pytest.approx(0.02 * 2 * math.pi)
    hold = Trajectory.hold(Pose([0.0, 0.0, 1.3]))
    assert hold.sample(123.0).pose == Pose([0.0, 0.0, 1.3])
    assert repr(sine) == "Trajectory(sine sway)"


def test_timed_poses() -> None:
    times = np.linspace(0.0, 2.0, 21)
    positions = np.column_stack([0.1 * np.sin(times), np.zeros_like(times), 1.26 + 0.0 * times])
    quaternions = np.tile([1.0, 0.0, 0.0, 0.0], (21, 1))
    t = Trajectory.timed_poses(times, positions, quaternions)
    m = t.sample(0.55)
    assert m.pose.position[0] == pytest.approx(0.1 * math.sin(0.55), abs=1e-4)
    assert m.twist[0] == pytest.approx(0.1 * math.cos(0.55), abs=1e-3)
    # held at the ends
    assert t.sample(-1.0).pose == Pose(positions[0])
    assert t.sample(5.0).pose == Pose(positions[-1], quaternions[-1])
    assert repr(t) == "Trajectory(timed poses to 2 s)"
    # lists are accepted
    Trajectory.timed_poses([0.0, 1.0], [[0, 0, 1.26], [0, 0, 1.3]], [[1, 0, 0, 0], [1, 0, 0, 0]])


@pytest.mark.parametrize(
    ("times", "positions", "quaternions", "match"),
    [
        ([0.0], [[0, 0, 1]], [[1, 0, 0, 0]], "times"),
        ([0.0, 0.0], [[0, 0, 1]] * 2, [[1, 0, 0, 0]] * 2, r"times\[1\]"),
        ([0.0, 1.0], [[0, 0, 1]] * 3, [[1, 0, 0, 0]] * 2, r"positions: expected shape \(2, 3\)"),
        ([0.0, 1.0], [[0, 0, 1]] * 2, [[1, 0, 0, 0], [2, 0, 0, 0]], r"poses\[1\]\.quaternion"),
        ([0.0, math.nan], [[0, 0, 1]] * 2, [[1, 0, 0, 0]] * 2, "times: element 1 is NaN"),
        ([[0.0, 1.0]], [[0, 0, 1]] * 2, [[1, 0, 0, 0]] * 2, r"times: expected shape \(N,\)"),
    ],
)
def test_timed_poses_errors(times: object, positions: object, quaternions: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Trajectory.timed_poses(times, positions, quaternions)  # type: ignore[arg-type]


def test_bad_axis_and_values() -> None:
    with pytest.raises(ValueError, match='axis: is "up"; expected surge'):
        Trajectory.basic(HOME, "up")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="invalid size = NaN: must be finite"):
        Trajectory.step(HOME, "heave", math.nan, 0.0)
    with pytest.raises(ValueError, match="invalid frequency = inf"):
        Trajectory.sine(HOME, "roll", 0.1, math.inf)
    with pytest.raises(ValueError, match="invalid frequency = -1: must be finite and >= 0"):
        Trajectory.sine(HOME, "roll", 0.1, -1.0)
    # beyond any platform: refused here, not run into infinities
    with pytest.raises(ValueError, match=r"invalid size = 1e300: must be within ±1e9"):
        Trajectory.step(HOME, "heave", 1e300, 0.0)
    with pytest.raises(ValueError, match=r"invalid amplitude = -2000000000: must be within ±1e9"):
        Trajectory.sine(HOME, "heave", -2e9, 1.0)
    with pytest.raises(ValueError, match=r"invalid frequency = 10000000000: with amplitude 0.05, the sine's peak speed"):
        Trajectory.sine(HOME, "heave", 0.05, 1e10)
    with pytest.raises(ValueError, match=r"poses\[1\].z = 1e300: must be within ±1e9"):
        Trajectory.timed_poses([0.0, 1.0], [[0.0, 0.0, 1.26], [0.0, 0.0, 1e300]], [[1.0, 0.0, 0.0, 0.0]] * 2)
    Trajectory.sine(HOME, "heave", 0.05, 500.0)  # the control Nyquist frequency of the default 1 kHz


@pytest.mark.parametrize("t", [math.nan, math.inf, -math.inf])
def test_sample_at_a_non_finite_time_raises_naming_t(t: float) -> None:
    for traj in [
        Trajectory.paper(HOME),
        Trajectory.timed_poses([0.0, 1.0], [[0.0, 0.0, 1.26], [0.1, 0.0, 1.26]], [[1.0, 0.0, 0.0, 0.0]] * 2),
        Trajectory.hold(HOME),
    ]:
        with pytest.raises(ValueError, match=r"^invalid t = (NaN|inf|-inf): must be finite$"):
            traj.sample(t)
