"""The FMUs of `stewart export-fmu` in a real FMI 2.0 importer (fmpy): both validate, the closed-loop FMU fed the
reference trajectory is the reference run, the plant FMU fed a run's valve commands is that run's plant, and bad
parameters or communication steps are fmi2Error with the reason in the FMU's log."""

from __future__ import annotations

import ctypes
import pathlib
import subprocess
from typing import Any

import numpy as np
import pytest
from fmpy import simulate_fmu  # type: ignore[import-untyped]
from fmpy.validation import validate_fmu  # type: ignore[import-untyped]
from scipy.spatial.transform import Rotation  # type: ignore[import-untyped]

import stewart

REPO = pathlib.Path(__file__).resolve().parents[3]
CLI = REPO / "target" / "release" / "stewart"
STEP = 1e-3
POSE = ["x", "y", "z", "qw", "qx", "qy", "qz"]
LEGS = range(1, 7)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, pathlib.Path]:
    """Both FMUs, exported by the release CLI with the library beside it."""
    out = tmp_path_factory.mktemp("fmu")
    paths = {"plant": out / "plant.fmu", "closed_loop": out / "closed_loop.fmu"}
    for kind, path in paths.items():
        extra = ["--closed-loop"] if kind == "closed_loop" else []
        done = subprocess.run([CLI, "export-fmu", *extra, "--out", path], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    return paths


def messages() -> tuple[list[str], Any]:
    """A list the FMU's log messages go into, and the logger that fills it."""
    log: list[str] = []

    def logger(env: Any, name: bytes, status: int, category: bytes, message: bytes) -> None:
        log.append(ctypes.string_at(message).decode() if isinstance(message, int) else message.decode())

    return log, logger


def test_both_fmus_validate(fmus: dict[str, pathlib.Path]) -> None:
    for path in fmus.values():
        assert validate_fmu(str(path)) == []


def test_the_closed_loop_fmu_on_the_reference_trajectory_is_the_reference_run(fmus: dict[str, pathlib.Path]) -> None:
    duration = 1.0
    run = stewart.simulate(duration=duration, record_rate=1 / STEP)
    home = stewart.Plant.preset("davliakos2008").geometry.neutral
    trajectory = stewart.Trajectory.paper(home)
    n = len(run)
    times = np.arange(n) * STEP
    names = ["desired_" + v for v in POSE]
    names += [f"desired_{d}{axis}" for d in ["v", "w", "a", "alpha"] for axis in "xyz"]
    table = np.zeros(n, dtype=[("time", np.float64)] + [(name, np.float64) for name in names])
    table["time"] = times
    for k, t in enumerate(times):
        m = trajectory.sample(t)
        row = [*m.pose.position, *m.pose.quaternion, *m.twist, *m.linear_acceleration, *m.angular_acceleration]
        for name, value in zip(names, row):
            table[name][k] = value
    outputs = POSE + [f"position_error_{a}" for a in "xyz"] + [f"orientation_error_{a}" for a in "xyz"]
    outputs += [f"valve_command_{i}" for i in LEGS] + [f"leg_length_{i}" for i in LEGS]
    result = simulate_fmu(
        str(fmus["closed_loop"]), stop_time=duration, output_interval=STEP, input=table, output=outputs
    )
    assert len(result) == n
    np.testing.assert_allclose(result["time"], run.time, rtol=0, atol=1e-12)
    fmu_position = np.stack([result[a] for a in "xyz"], axis=1)
    fmu_quaternion = np.stack([result[q] for q in ["qw", "qx", "qy", "qz"]], axis=1)
    np.testing.assert_allclose(fmu_position, run.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fmu_quaternion, run.quaternion, rtol=0, atol=1e-9)
    lengths = np.stack([result[f"leg_length_{i}"] for i in LEGS], axis=1)
    np.testing.assert_allclose(lengths, run.leg_lengths, rtol=0, atol=1e-9)
    # after a step the FMU shows the command held over it and the errors of the inputs given before it
    commands = np.stack([result[f"valve_command_{i}"] for i in LEGS], axis=1)
    np.testing.assert_allclose(commands[1:], run.currents[:-1], rtol=0, atol=1e-9 * np.abs(run.currents).max())
    position_error = np.stack([result[f"position_error_{a}"] for a in "xyz"], axis=1)
    np.testing.assert_allclose(position_error[1:], run.desired_position[:-1] - run.position[1:], rtol=0, atol=1e-9)
    held = Rotation.from_quat(run.desired_quaternion[:-1], scalar_first=True)
    actual = Rotation.from_quat(run.quaternion[1:], scalar_first=True)
    orientation_error = np.stack([result[f"orientation_error_{a}"] for a in "xyz"], axis=1)
    np.testing.assert_allclose(orientation_error[1:], (held * actual.inv()).as_rotvec(), rtol=0, atol=1e-9)
    # it tracked the reference: millimetres, not the 0.1 m of the start
    assert np.abs(run.position_error[n // 2 :]).max() < 0.01


def test_the_plant_fmu_fed_a_run_s_commands_is_that_run_s_plant(fmus: dict[str, pathlib.Path]) -> None:
    duration = 0.5
    run = stewart.simulate(duration=duration, record_rate=1 / STEP)
    n = len(run)
    names = [f"valve_command_{i}" for i in LEGS]
    table = np.zeros(n, dtype=[("time", np.float64)] + [(name, np.float64) for name in names])
    table["time"] = np.arange(n) * STEP
    # a record's commands are those held from its time on
    for i, name in enumerate(names):
        table[name] = run.currents[:, i]
    outputs = POSE + [f"leg_length_{i}" for i in LEGS] + [f"leg_speed_{i}" for i in LEGS]
    outputs += [f"pressure_{side}_{i}" for i in LEGS for side in ["cap", "rod"]] + [f"leg_force_{i}" for i in LEGS]
    result = simulate_fmu(str(fmus["plant"]), stop_time=duration, output_interval=STEP, input=table, output=outputs)
    assert len(result) == n

    def column(stem: str) -> np.ndarray[Any, np.dtype[np.float64]]:
        return np.stack([result[f"{stem}_{i}"] for i in LEGS], axis=1)

    np.testing.assert_allclose(np.stack([result[a] for a in "xyz"], axis=1), run.position, rtol=0, atol=1e-9)
    fmu_quaternion = np.stack([result[q] for q in ["qw", "qx", "qy", "qz"]], axis=1)
    np.testing.assert_allclose(fmu_quaternion, run.quaternion, rtol=0, atol=1e-9)
    np.testing.assert_allclose(column("leg_length"), run.leg_lengths, rtol=0, atol=1e-9)
    np.testing.assert_allclose(column("leg_speed"), run.leg_speeds, rtol=0, atol=1e-9)
    scale = np.abs(run.pressures).max()
    np.testing.assert_allclose(column("pressure_cap"), run.pressures[:, :, 0], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(column("pressure_rod"), run.pressures[:, :, 1], rtol=0, atol=1e-9 * scale)
    forces = np.abs(run.leg_forces).max()
    np.testing.assert_allclose(column("leg_force"), run.leg_forces, rtol=0, atol=1e-9 * forces)
    # the run moved the platform: the comparison is not of two resting plants
    assert np.ptp(run.position[:, 1]) > 0.05


@pytest.mark.parametrize(
    ("kind", "start_values", "reason"),
    [
        ("plant", {"supply_pressure": -1.0}, "supply"),
        ("plant", {"mass": 0.0}, "mass = 0"),
        ("plant", {"dt": 0.01}, "stability bound"),
        ("closed_loop", {"damping": -1.0}, "damping"),
        ("closed_loop", {"natural_frequency": float("nan")}, "natural_frequency"),
        ("closed_loop", {"control_rate": 0.0}, "control_rate"),
    ],
)
def test_a_bad_parameter_is_an_fmi2_error_with_the_reason_logged(
    fmus: dict[str, pathlib.Path], kind: str, start_values: dict[str, float], reason: str
) -> None:
    log, logger = messages()
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(str(fmus[kind]), stop_time=0.01, output_interval=STEP, start_values=start_values, logger=logger)
    assert any(reason in m for m in log), log


def test_a_communication_step_that_is_not_a_multiple_of_dt_is_refused_with_a_message(
    fmus: dict[str, pathlib.Path],
) -> None:
    for path in fmus.values():
        log, logger = messages()
        with pytest.raises(Exception, match="fmi2DoStep"):
            simulate_fmu(str(path), stop_time=0.01, output_interval=1.5e-4, logger=logger)
        assert any("not a whole multiple of the internal step" in m for m in log), log
