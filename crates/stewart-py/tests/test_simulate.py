"""stewart.simulate and Run: options, arrays, summary (equal to the CLI's), errors, MCAP."""

from __future__ import annotations

import errno
import json
import math
import os
import pathlib
import re
import stat
import subprocess
import tempfile

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import stewart

REPO = pathlib.Path(__file__).resolve().parents[3]
CLI = REPO / "target" / "release" / "stewart"
ERROR_METRICS = [
    "rms_estimated_position_error_m",
    "max_estimated_orientation_error_after_transient_rad",
    "rms_position_error_m",
    "max_position_error_m",
    "rms_orientation_error_rad",
    "max_orientation_error_rad",
    "rms_position_error_after_transient_m",
    "max_position_error_after_transient_m",
    "rms_orientation_error_after_transient_rad",
    "max_orientation_error_after_transient_rad",
    "settling_time_s",
]


@pytest.fixture(scope="module")
def run() -> stewart.Run:
    return stewart.simulate(duration=1)


def test_arrays(run: stewart.Run) -> None:
    n = 501  # 500 Hz for 1 s, both ends
    assert len(run) == n
    shapes = {
        "time": (n,), "position": (n, 3), "desired_position": (n, 3), "position_error": (n, 3),
        "quaternion": (n, 4), "desired_quaternion": (n, 4), "orientation_error": (n, 3),
        "leg_lengths": (n, 6), "leg_speeds": (n, 6), "currents": (n, 6), "leg_forces": (n, 6),
        "pressures": (n, 6, 2), "valve_flows": (n, 6, 2), "supply_flow": (n,), "power": (n,),
        "estimated_position_error": (n, 3), "estimated_orientation_error": (n, 3),
    }  # fmt: skip
    for name, shape in shapes.items():
        a = getattr(run, name)
        assert a.shape == shape, name
        assert a.dtype == np.float64 and a.flags.c_contiguous, name
        assert np.isfinite(a).all(), name
    assert run.saturated.shape == (n,) and run.saturated.dtype == np.bool_
    np.testing.assert_allclose(run.time, np.arange(n) / 500.0, atol=1e-12)
    np.testing.assert_allclose(run.position_error, run.desired_position - run.position, atol=1e-15)
    # the exact model: the controller's FK sees the true pose
    np.testing.assert_allclose(run.estimated_position_error, run.position_error, atol=1e-9)
    np.testing.assert_allclose(run.estimated_orientation_error, run.orientation_error, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(run.quaternion, axis=1), 1.0, atol=1e-12)
    # starts at rest at the neutral pose; the paper's desired pose is 0.1 m away in y
    np.testing.assert_allclose(run.position[0], [0.0, 0.0, 1.26], atol=1e-15)
    np.testing.assert_allclose(run.desired_position[0], [0.0, 0.1, 1.26], atol=1e-15)
    np.testing.assert_allclose(run.power, (70e5 - 1e5) * run.supply_flow, rtol=1e-12)
    assert run.duration == 1.0 and run.wall_time > 0
    assert isinstance(run.final_state, stewart.State)
    assert run.final_state.pose == stewart.Pose(run.position[-1], run.quaternion[-1])
    assert repr(run).startswith("Run(samples=501, duration=1.0")


def test_summary_equals_the_cli(run: stewart.Run) -> None:
    out = subprocess.run(
        [str(CLI), "simulate", "--json", "--no-mcap", "--no-progress", "--duration", "1"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    cli = json.loads(out)
    summary = run.summary()
    assert set(summary) == set(cli)
    for key in ERROR_METRICS + ["peak_current_a", "peak_leg_force_n", "peak_supply_flow_m3s", "energy_j", "steps"]:
        assert summary[key] == cli[key], key
    assert 0.0 < summary["rms_position_error_after_transient_m"] < 0.01


def test_options(run: stewart.Run) -> None:
    defaults = stewart.default_options()
    assert defaults["duration"] == 10.0 and defaults["scenario"] == "paper" and defaults["controller"] == "model-based"
    options = run.options()
    assert set(options) == set(defaults)
    assert options == {**defaults, "duration": 1.0}


def test_docstring_lists_every_option() -> None:
    doc = stewart.simulate.__doc__ or ""
    for key in stewart.default_options():
        assert f"`{key}`" in doc, key


@pytest.mark.parametrize(
    "options",
    [
        {"scheme": "js"},
        {"scheme": "os", "law": "force-loop"},
        {"controller": "pid"},
        {"plant": "ideal", "control_rate": "continuous"},
        {"scenario": "heave", "saturation": "clip"},
        {"scenario": "step", "axis": "roll", "step_size": 0.02, "step_time": 0.05},
        {"scenario": "sine", "sine_amplitude": 0.01, "sine_frequency": 2},
        {"control_rate": 500, "record_rate": 100, "dt": 5e-5},
        {"length_noise": 1e-5, "sensor_seed": np.int64(3), "speed_resolution": 1e-4},
        {"mismatch": 0.05, "mismatch_seed": 7, "natural_frequency": 20.0, "damping": np.float32(0.9)},
        {"preset": "bose", "theta_s_deg": 12, "controller": "pid", "pid_kp": 200.0},
    ],
)
def test_option_combinations(options: dict[str, object]) -> None:
    r = stewart.simulate(duration=0.2, **options)  # type: ignore[arg-type]
    assert np.isfinite(r.position).all()
    assert r.summary()["duration_s"] == pytest.approx(0.2)


def test_control_rate_number_or_text() -> None:
    a = stewart.simulate(duration=0.1, control_rate=500)
    b = stewart.simulate(duration=0.1, control_rate="500")
    assert a.options()["control_rate"] == "500"
    np.testing.assert_array_equal(a.position, b.position)


def test_trajectory_scenario(tmp_path: pathlib.Path) -> None:
    home = stewart.Geometry.preset("davliakos2008").neutral
    by_name = stewart.simulate(duration=0.3)
    by_object = stewart.simulate(duration=0.3, scenario=stewart.Trajectory.paper(home))
    np.testing.assert_array_equal(by_name.position, by_object.position)
    assert by_object.options()["scenario"] == "python"
    t = np.linspace(0, 0.3, 4)
    samples = stewart.Trajectory.timed_poses(t, [[0, 0, 1.26 + 0.05 * x] for x in t], [[1, 0, 0, 0]] * 4)
    r = stewart.simulate(duration=0.3, scenario=samples)
    assert r.desired_position[-1, 2] == pytest.approx(1.26 + 0.015)
    r.write_mcap(tmp_path / "samples.mcap")
    meta = _mcap(tmp_path / "samples.mcap")["metadata"]
    assert isinstance(meta, dict)
    assert meta["parameters"]["python.scenario"] == "Trajectory(timed poses to 0.3 s)"
    assert meta["parameters"]["config.scenario"] == "python"


def test_csv_scenario(tmp_path: pathlib.Path) -> None:
    p = tmp_path / "poses.csv"
    p.write_text("t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n1,0,0,1.30,1,0,0,0\n")
    r = stewart.simulate(duration=0.2, scenario=f"csv:{p}")
    assert r.desired_position[-1, 2] > 1.26
    # a malformed line is a ValueError naming file, line and field
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n# a comment\n1,0,zero,1.30,1,0,0,0\n")
    with pytest.raises(ValueError, match="^" + re.escape(f'{bad}:4:3: y = "zero" is not a number') + "$"):
        stewart.simulate(duration=0.2, scenario=f"csv:{bad}")


@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({"duraton": 1.0}, ValueError, "unknown option 'duraton'; expected one of preset, theta_s_deg, duration"),
        ({"duration": "fast"}, TypeError, "duration: expected a number, got str"),
        ({"duration": [1.0]}, TypeError, "duration: expected a number, got list"),
        ({"duration": None}, TypeError, "duration: expected a number, got None"),
        ({"duration": True}, TypeError, "duration: expected a number, got bool"),
        ({"theta_s_deg": "5"}, TypeError, "theta_s_deg: expected a number or None, got str"),
        ({"law": 1}, TypeError, "law: expected str, got int"),
        ({"duration": -1.0}, ValueError, "invalid duration = -1: must be finite and > 0"),
        ({"duration": math.nan}, ValueError, "invalid duration = NaN: must be finite"),
        ({"dt": 1e-2}, ValueError, "invalid dt = 0.01: exceeds this plant's RK4 stability bound"),
        ({"scheme": "nope"}, ValueError, "invalid scheme = nope: expected one of oejf, js, os"),
        ({"controller": "magic"}, ValueError, "controller"),
        ({"controller": 3}, TypeError, "controller: expected a controller name"),
        ({"scenario": 3}, TypeError, "scenario: expected a scenario name"),
        ({"scenario": "zigzag"}, ValueError, "invalid scenario = zigzag"),
        ({"control_rate": "fast"}, ValueError, "invalid control_rate = fast"),
        ({"control_rate": 1e5}, ValueError, "control_rate"),
        ({"mismatch_seed": -1}, ValueError, "mismatch_seed"),
        ({"mismatch_seed": 1.5}, TypeError, "mismatch_seed"),
        ({"mismatch": 0.05, "dynamic_mismatch": 0.05}, ValueError, "give it or dynamic_mismatch, not both"),
        ({"kinematic_mismatch": 1.5, "mismatch_seed": 2}, ValueError, "invalid kinematic_mismatch = 1.5"),
        ({"bulk_modulus_mismatch": -1.0}, ValueError, "invalid bulk_modulus_mismatch = -1"),
        ({"preset": "bose"}, ValueError, "invalid valve = proportional"),
        ({"scenario": "csv:/nonexistent.csv"}, FileNotFoundError, "No such file or directory: '/nonexistent.csv'"),
    ],
)
def test_bad_options(options: dict[str, object], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        stewart.simulate(**options)  # type: ignore[arg-type]


def test_simulation_error() -> None:
    # noise so large that no pose realises the measured lengths: FK fails in the controller
    with pytest.raises(stewart.SimulationError) as info:
        stewart.simulate(duration=0.2, length_noise=0.5)
    e = info.value
    assert isinstance(e, stewart.StewartError)
    assert e.kind == "control" and e.time == 0.0
    assert "forward kinematics" in e.reason
    # two measured lengths differ by more than their joints allow: FK refuses them before iterating
    assert isinstance(e.__cause__, ValueError)
    assert "no pose realises these lengths" in str(e.__cause__)


def _mcap(path: pathlib.Path) -> dict[str, object]:
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        channels = {c.id: c for c in summary.channels.values()}
        counts = {channels[k].topic: v for k, v in summary.statistics.channel_message_counts.items()}
        schemas = {channels[c.id].topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding)
                   for c in summary.channels.values()}  # fmt: skip
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        raw = [m.data for _, _, m in reader.iter_messages(topics=["/state"])]
        states = [d for _, _, _, d in reader.iter_decoded_messages(topics=["/state"])]
        tfs = [d for _, _, _, d in reader.iter_decoded_messages(topics=["/tf"])]
    return {"counts": counts, "schemas": schemas, "metadata": metadata, "states": states, "raw": raw, "tfs": tfs}


def test_write_mcap(tmp_path: pathlib.Path) -> None:
    run = stewart.simulate(duration=0.5)
    path = tmp_path / "run.mcap"
    run.write_mcap(path)
    assert not (tmp_path / "run.mcap.partial").exists()
    m = _mcap(path)
    n = len(run)  # 251 at 500 Hz
    assert n == 251
    # one scene per record_rate / scene_rate = 10 records
    assert m["counts"] == {"/tf": n, "/state": n, "/scene": 26}
    assert m["schemas"] == {
        "/tf": ("foxglove.FrameTransforms", "protobuf"),
        "/scene": ("foxglove.SceneUpdate", "protobuf"),
        "/state": ("state.State", "protobuf"),
    }
    meta = m["metadata"]
    assert isinstance(meta, dict)
    params = meta["parameters"]
    assert params["config.duration"] == "0.5" and params["config.scenario"] == "paper"
    assert params["version"] == stewart.__version__
    assert float(params["plant.mass"]) == 300.0
    assert meta["summary"]["status"] == "complete"
    states = m["states"]
    assert isinstance(states, list)
    assert [s.t for s in states] == run.time.tolist()
    # the plot series are single precision
    np.testing.assert_array_equal(np.array([list(s.leg_force) for s in states], dtype=np.float32), run.leg_forces.astype(np.float32))
    tfs = m["tfs"]
    assert isinstance(tfs, list)
    assert tfs[-1].transforms[0].translation.z == run.position[-1, 2]
    # a string path works too, and the Python controller is recorded
    other = stewart.simulate(duration=0.1, record_rate=100, scene_rate=100, controller=lambda t, l, v: np.zeros(6))
    other.write_mcap(str(tmp_path / "other.mcap"))
    o = _mcap(tmp_path / "other.mcap")
    assert o["counts"] == {"/tf": 11, "/state": 11, "/scene": 11}
    assert isinstance(o["metadata"], dict)
    assert o["metadata"]["parameters"]["python.controller"] == "Python callable test_write_mcap.<locals>.<lambda>"


def test_write_mcap_error(tmp_path: pathlib.Path) -> None:
    run = stewart.simulate(duration=0.05)
    # the operating system's error, as Python's own open() would raise it
    with pytest.raises(FileNotFoundError) as info:
        run.write_mcap(tmp_path / "missing" / "run.mcap")
    assert info.value.errno == errno.ENOENT
    assert info.value.filename == str(tmp_path / "missing")
    (tmp_path / "a-file").write_text("")
    with pytest.raises(NotADirectoryError) as not_a_folder:
        run.write_mcap(tmp_path / "a-file" / "run.mcap")
    assert not_a_folder.value.filename == str(tmp_path / "a-file")


def test_write_mcap_keeps_an_existing_file_unless_asked(tmp_path: pathlib.Path) -> None:
    run = stewart.simulate(duration=0.05)
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    with pytest.raises(FileExistsError, match="pass overwrite=True to replace it") as info:
        run.write_mcap(notes)
    assert info.value.errno == errno.EEXIST and info.value.filename == str(notes)
    assert notes.read_text() == "my notes"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
    run.write_mcap(notes, overwrite=True)
    counts = _mcap(notes)["counts"]
    assert isinstance(counts, dict) and counts["/tf"] == len(run)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
    # the empty file a temporary-file helper creates holds nothing to lose: it is filled
    with tempfile.NamedTemporaryFile(suffix=".mcap", dir=tmp_path) as f:
        run.write_mcap(f.name)
        counts = _mcap(pathlib.Path(f.name))["counts"]
        assert isinstance(counts, dict) and counts["/tf"] == len(run)


def test_write_mcap_refuses_what_is_not_a_regular_file(tmp_path: pathlib.Path) -> None:
    run = stewart.simulate(duration=0.05)
    pipe, folder, null = tmp_path / "pipe", tmp_path / "folder", tmp_path / "null"
    os.mkfifo(pipe)
    folder.mkdir()
    null.symlink_to("/dev/null")
    # the operating system's error for a directory, as open() raises it
    with pytest.raises(IsADirectoryError) as info:
        run.write_mcap(folder, overwrite=True)
    assert info.value.errno == errno.EISDIR and info.value.filename == str(folder)
    with pytest.raises(OSError, match=re.escape(f"{pipe}: cannot replace: it is a named pipe (FIFO), not a regular file")):
        run.write_mcap(pipe)
    with pytest.raises(OSError, match="it is a symbolic link to a character device, not a regular file"):
        run.write_mcap(null)
    # refused before anything is written: each is as it was, nothing beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder", "null", "pipe"]
    assert stat.S_ISFIFO(pipe.lstat().st_mode) and not any(folder.iterdir())
    assert os.readlink(null) == "/dev/null" and stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_write_mcap_refuses_the_runs_scenario_file(tmp_path: pathlib.Path) -> None:
    poses = tmp_path / "poses.csv"
    text = "t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n1,0,0,1.30,1,0,0,0\n"
    poses.write_text(text)
    run = stewart.simulate(duration=0.05, scenario=f"csv:{poses}")
    link = tmp_path / "link.csv"
    link.symlink_to(poses)
    for target in (poses, tmp_path / "." / "poses.csv"):
        with pytest.raises(OSError, match="it is the scenario's CSV file, an input of the run"):
            run.write_mcap(target)
    # a symbolic link is refused as such (the move would replace the link)
    with pytest.raises(OSError, match="it is a symbolic link: name the file it points to"):
        run.write_mcap(link, overwrite=True)
    assert poses.read_text() == text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.csv", "poses.csv"]


def test_cli_mcap_reads_back_the_same(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "cli.mcap"
    subprocess.run(
        [str(CLI), "simulate", "--no-progress", "--duration", "0.5", "--out", str(path)],
        check=True,
        capture_output=True,
    )
    ours = tmp_path / "py.mcap"
    stewart.simulate(duration=0.5).write_mcap(ours)
    cli, py = _mcap(path), _mcap(ours)
    assert cli["counts"] == py["counts"] and cli["schemas"] == py["schemas"]
    assert cli["raw"] == py["raw"]
    assert isinstance(cli["metadata"], dict) and isinstance(py["metadata"], dict)
    assert cli["metadata"]["parameters"] == py["metadata"]["parameters"]


def test_the_adaptive_integrator_from_python_matches_the_cli_and_counts_its_work() -> None:
    adaptive = stewart.simulate(duration=0.5, integrator="bs3").summary()
    rk4 = stewart.simulate(duration=0.5).summary()
    # RK4: 4 evaluations per step and one per record, never a rejection
    assert rk4["derivative_evaluations"] == 4 * rk4["steps"] + 251 and rk4["rejected_steps"] == 0
    assert 0 < adaptive["derivative_evaluations"] < rk4["derivative_evaluations"] / 2
    # at least one step per controller tick
    assert adaptive["steps"] >= 500
    assert abs(adaptive["rms_position_error_m"] - rk4["rms_position_error_m"]) < 1e-6
    out = subprocess.run(
        [str(CLI), "simulate", "--json", "--no-mcap", "--no-progress", "--duration", "0.5", "--integrator", "bs3"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    cli = json.loads(out)
    for key in ["steps", "rejected_steps", "derivative_evaluations", "rms_position_error_m", "energy_j"]:
        assert adaptive[key] == cli[key], key


def test_a_bad_tolerance_names_itself() -> None:
    with pytest.raises(ValueError, match="rtol.*must be finite and > 0"):
        stewart.simulate(duration=0.01, integrator="bs3", rtol=-1.0)
    with pytest.raises(ValueError, match="atol.*must be finite and > 0"):
        stewart.simulate(duration=0.01, integrator="bs3", atol=math.nan)


def test_a_continuous_law_needs_rk4() -> None:
    with pytest.raises(ValueError, match="control_rate.*rk4"):
        stewart.simulate(duration=0.01, integrator="bs3", control_rate="continuous")


def test_a_kinematic_error_separates_the_estimated_error_from_the_true_one() -> None:
    exact = stewart.simulate(duration=1.5, dynamic_mismatch=0.05).summary()
    kinematic = stewart.simulate(duration=1.5, kinematic_mismatch=0.05).summary()
    key = "rms_position_error_after_transient_m"
    assert exact[key] == pytest.approx(exact["rms_estimated_position_error_after_transient_m"], abs=1e-9)
    # the controller tracks its own estimate; the true pose is centimetres away
    assert kinematic[key] > 5 * kinematic["rms_estimated_position_error_after_transient_m"]
    assert kinematic[key] > 0.005
