"""Every message of a run's MCAP file, decoded by an independent reader (the
`mcap` reader with the protobuf decoder of `mcap-protobuf-support`, which
builds its classes from the schemas in the file), against the run itself."""

from __future__ import annotations

import json
import pathlib
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import stewart

TOPICS = {"/tf": "foxglove.FrameTransforms", "/scene": "foxglove.SceneUpdate", "/state": "state.State"}


def _read(path: pathlib.Path) -> tuple[dict[str, list[tuple[int, Any]]], dict[str, dict[str, str]]]:
    """Decoded messages per topic as (log time, message), and the metadata records."""
    messages: dict[str, list[tuple[int, Any]]] = {t: [] for t in TOPICS}
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema is not None and schema.encoding == "protobuf"
            assert channel.message_encoding == "protobuf"
            assert schema.name == TOPICS[channel.topic]
            assert message.publish_time == message.log_time
            messages[channel.topic].append((message.log_time, decoded))
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return messages, metadata


def _matrix(w: float, x: float, y: float, z: float) -> np.ndarray[Any, np.dtype[np.float64]]:
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _leg_colour(force: float, saturated: bool, stall: tuple[float, float]) -> list[float]:
    """The README's leg colours: red while saturated; else grey at no force,
    shading linearly to orange at the extending stall force A1 ps - A2 pT and
    to blue at the retracting one A1 pT - A2 ps."""
    if saturated:
        return [0.9, 0.1, 0.1, 1.0]
    grey, orange, blue = np.array([0.75, 0.75, 0.75]), np.array([1.0, 0.55, 0.0]), np.array([0.15, 0.45, 1.0])
    share = min(force / stall[0], 1.0) if force >= 0 else min(force / stall[1], 1.0)
    end = orange if force >= 0 else blue
    return [*(grey + share * (end - grey)), 1.0]


def _ns(t: float) -> int:
    return round(t * 1e9)


def _stamp(ts: Any) -> int:
    """A google.protobuf.Timestamp in nanoseconds."""
    return int(ts.seconds) * 1_000_000_000 + int(ts.nanos)


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[stewart.Run, pathlib.Path]:
    # the paper's sine: the platform moves and turns, so the legs do too
    run = stewart.simulate(duration=0.5)
    path = tmp_path_factory.mktemp("decode") / "run.mcap"
    run.write_mcap(path)
    return run, path


def test_tf_is_the_run_pose_at_simulated_time(written: tuple[stewart.Run, pathlib.Path]) -> None:
    run, path = written
    tf = _read(path)[0]["/tf"]
    assert len(tf) == len(run) == 251
    for k, (log_time, msg) in enumerate(tf):
        assert log_time == _ns(run.time[k])
        actual, desired = msg.transforms
        for frame, child, position, quaternion in [
            (actual, "platform", run.position[k], run.quaternion[k]),
            (desired, "platform_desired", run.desired_position[k], run.desired_quaternion[k]),
        ]:
            assert (frame.parent_frame_id, frame.child_frame_id) == ("world", child)
            assert _stamp(frame.timestamp) == log_time
            # doubles on both sides: equal, not close
            assert [frame.translation.x, frame.translation.y, frame.translation.z] == position.tolist()
            r = frame.rotation
            assert [r.w, r.x, r.y, r.z] == quaternion.tolist()


def test_state_is_the_run_in_single_precision(written: tuple[stewart.Run, pathlib.Path]) -> None:
    run, path = written
    state = _read(path)[0]["/state"]
    assert len(state) == len(run)
    f32 = np.float32
    for k, (log_time, s) in enumerate(state):
        assert log_time == _ns(run.time[k]) and s.t == run.time[k]
        assert [s.x, s.y, s.z] == run.position[k].astype(f32).tolist()
        assert [s.x_des, s.y_des, s.z_des] == run.desired_position[k].astype(f32).tolist()
        assert [s.ex, s.ey, s.ez] == run.position_error[k].astype(f32).tolist()
        assert [s.erx, s.ery, s.erz] == run.orientation_error[k].astype(f32).tolist()
        assert s.position_error == f32(np.linalg.norm(run.position_error[k]))
        assert s.orientation_error == pytest.approx(np.linalg.norm(run.orientation_error[k]), rel=1e-6)
        for field, series in [
            ("leg_length", run.leg_lengths),
            ("leg_speed", run.leg_speeds),
            ("current", run.currents),
            ("leg_force", run.leg_forces),
            ("p_cap", run.pressures[:, :, 0]),
            ("p_rod", run.pressures[:, :, 1]),
            ("q_cap", run.valve_flows[:, :, 0]),
            ("q_rod", run.valve_flows[:, :, 1]),
        ]:
            assert list(getattr(s, field)) == series[k].astype(f32).tolist(), field
        assert s.supply_flow == f32(run.supply_flow[k]) and s.power == f32(run.power[k])
        assert s.saturated == bool(run.saturated[k])
        _assert_estimated_error(s, run, k)
    # without model error the controller's estimate is the true error (to FK's tolerance)
    np.testing.assert_allclose(run.estimated_position_error, run.position_error, rtol=0, atol=1e-9)
    for _, s in state:
        true, estimated = _errors(s)
        np.testing.assert_allclose(estimated, true, rtol=1e-6, atol=1e-9)


def _assert_estimated_error(s: Any, run: stewart.Run, k: int) -> None:
    """The `/state` message `s` holds sample k's estimated error, in single precision."""
    f32 = np.float32
    assert [s.ex_est, s.ey_est, s.ez_est] == run.estimated_position_error[k].astype(f32).tolist()
    assert [s.erx_est, s.ery_est, s.erz_est] == run.estimated_orientation_error[k].astype(f32).tolist()
    assert s.estimated_position_error == pytest.approx(np.linalg.norm(run.estimated_position_error[k]), rel=1e-6)
    assert s.estimated_orientation_error == pytest.approx(
        np.linalg.norm(run.estimated_orientation_error[k]), rel=1e-6
    )


def _errors(s: Any) -> tuple[np.ndarray[Any, np.dtype[np.float64]], np.ndarray[Any, np.dtype[np.float64]]]:
    """The true and the estimated error of a `/state` message: the six
    components, then the two norms."""
    true = [s.ex, s.ey, s.ez, s.erx, s.ery, s.erz, s.position_error, s.orientation_error]
    estimated = [s.ex_est, s.ey_est, s.ez_est, s.erx_est, s.ery_est, s.erz_est]
    estimated += [s.estimated_position_error, s.estimated_orientation_error]
    return np.array(true), np.array(estimated)


def test_state_holds_the_estimated_error_apart_from_the_true_one(tmp_path: pathlib.Path) -> None:
    """With the controller's joints 5 % out, the file holds the run's
    estimated error, which is not the true one."""
    run = stewart.simulate(duration=0.3, kinematic_mismatch=0.05)
    path = tmp_path / "kinematic.mcap"
    run.write_mcap(path)
    state = _read(path)[0]["/state"]
    assert len(state) == len(run) == 151
    for k, (_, s) in enumerate(state):
        _assert_estimated_error(s, run, k)
        true, estimated = _errors(s)
        assert [s.ex, s.ey, s.ez] == run.position_error[k].astype(np.float32).tolist()
        # OEJF through the scaled joints puts the estimated pose centimetres off
        assert np.linalg.norm(true[:3] - estimated[:3]) > 5e-3, k


def test_scene_legs_end_at_their_joints(written: tuple[stewart.Run, pathlib.Path]) -> None:
    run, path = written
    scene = _read(path)[0]["/scene"]
    geometry = stewart.Geometry.preset("davliakos2008")
    base, platform = geometry.base_joints, geometry.platform_joints
    p = stewart.Plant.preset("davliakos2008").parameters()
    a1, a2, ps, pt = p["cap_area"], p["rod_area"], p["supply_pressure"], p["tank_pressure"]
    stall = (a1 * ps - a2 * pt, a1 * pt - a2 * ps)
    # one scene per record_rate / scene_rate = 10 records
    assert len(scene) == 26
    # the colours of both kinds are seen: saturated at the start, by force later
    assert 0 < run.saturated[::10].sum() < 26
    for j, (log_time, update) in enumerate(scene):
        k = 10 * j
        assert log_time == _ns(run.time[k])
        assert list(update.deletions) == []
        entities = {e.id: e for e in update.entities}
        assert list(entities) == ["base", "platform", "platform_desired", "legs"]
        for e in update.entities:
            assert _stamp(e.timestamp) == log_time
            assert e.frame_id == {"base": "world", "legs": "world"}.get(e.id, e.id)
            assert e.frame_locked == (e.frame_id != "world")
        for name, joints in [("base", base), ("platform", platform), ("platform_desired", platform)]:
            (line,) = entities[name].lines
            assert line.type == 1  # LINE_LOOP
            np.testing.assert_array_equal([[p.x, p.y, p.z] for p in line.points], joints)
        # the platform joints in the world, from the run's pose
        tops = run.position[k] + platform @ _matrix(*run.quaternion[k]).T
        legs = entities["legs"].cylinders
        assert len(legs) == 6
        for i, c in enumerate(legs):
            q = c.pose.orientation
            # the cylinder's local z axis, half its length
            axis = _matrix(q.w, q.x, q.y, q.z) @ [0.0, 0.0, 0.5 * c.size.z]
            centre = np.array([c.pose.position.x, c.pose.position.y, c.pose.position.z])
            np.testing.assert_allclose(centre - axis, base[i], rtol=0, atol=1e-9)
            np.testing.assert_allclose(centre + axis, tops[i], rtol=0, atol=1e-9)
            assert c.size.z == pytest.approx(np.linalg.norm(tops[i] - base[i]), abs=1e-9)
            assert c.size.x == c.size.y > 0
            want = _leg_colour(run.leg_forces[k, i], bool(run.saturated[k]), stall)
            np.testing.assert_allclose([c.color.r, c.color.g, c.color.b, c.color.a], want, rtol=0, atol=1e-12)


def test_metadata_values_are_plain_text(written: tuple[stewart.Run, pathlib.Path]) -> None:
    run, path = written
    metadata = _read(path)[1]
    params, summary = metadata["parameters"], metadata["summary"]
    assert params["config.scenario"] == "paper" and params["config.controller"] == run.options()["controller"]
    assert float(params["config.duration"]) == 0.5
    assert summary["status"] == "complete"
    assert float(summary["rms_position_error_m"]) == run.summary()["rms_position_error_m"]
    for record in (params, summary):
        for key, value in record.items():
            assert not value.startswith('"'), (key, value)


def test_equal_runs_give_equal_bytes(written: tuple[stewart.Run, pathlib.Path], tmp_path: pathlib.Path) -> None:
    run, path = written
    again = tmp_path / "again.mcap"
    stewart.simulate(duration=0.5).write_mcap(again)
    assert again.read_bytes() == path.read_bytes()


LAYOUT = pathlib.Path(__file__).resolve().parents[3] / "examples" / "foxglove" / "stewart-layout.json"


def _panels(node: Any) -> list[str]:
    """The panel ids of a layout tree (a panel id, or a split of two trees)."""
    if isinstance(node, str):
        return [node]
    assert set(node) <= {"direction", "first", "second", "splitPercentage"}, node
    assert node["direction"] in ("row", "column"), node
    return _panels(node["first"]) + _panels(node["second"])


def _resolve(message: Any, path: str) -> Any:
    """A Foxglove message path's field (`a.b[0]`) in a decoded message."""
    value = message
    for part in path.split("."):
        name, _, index = part.partition("[")
        value = getattr(value, name)
        if index:
            value = value[int(index.rstrip("]"))]
    return value


def test_the_example_layout_shows_what_a_run_writes(written: tuple[stewart.Run, pathlib.Path]) -> None:
    """The layout's panels, topics, frames and plot paths exist in a real
    run's file (the layout follows Foxglove's documented format; it is not
    opened in the app here)."""
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    assert set(layout) == {"configById", "globalVariables", "userNodes", "linkedGlobalVariables",
                           "playbackConfig", "layout"}  # fmt: skip
    panels = _panels(layout["layout"])
    assert sorted(panels) == sorted(layout["configById"]), "every panel is placed once and configured"
    assert {p.split("!")[0] for p in panels} == {"3D", "Plot"}
    messages, _ = _read(written[1])
    frames = {t.parent_frame_id for _, m in messages["/tf"] for t in m.transforms}
    frames |= {t.child_frame_id for _, m in messages["/tf"] for t in m.transforms}
    paths = 0
    for pid, config in layout["configById"].items():
        if pid.startswith("3D!"):
            assert config["followTf"] in frames
            assert set(config["topics"]) <= set(TOPICS)
            assert {k.removeprefix("frame:") for k in config["transforms"]} <= frames
            continue
        for series in config["paths"]:
            topic, _, field = series["value"].partition(".")
            assert topic in messages and messages[topic], series
            value = _resolve(messages[topic][-1][1], field)
            assert isinstance(value, (float, int)), (series, value)
            paths += 1
    assert paths >= 5, "errors, one leg's force and command, supply flow"
