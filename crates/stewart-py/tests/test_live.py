"""`stewart.simulate(live=...)`: the run served over the Foxglove WebSocket
protocol while it is computed, read by an independent client (the
`websockets` package, with the protobuf decoder of `mcap-protobuf-support`
built from the schema the server advertises) and compared with the Run.

The server negotiates the subprotocol `foxglove.sdk.v1` (it refuses an
offer of only the older `foxglove.websocket.v1`). `wait_for_client` holds
the first record until the client has subscribed; a client that reads slower
than the run may still miss messages (the server's queue is bounded)."""

from __future__ import annotations

import base64
import json
import socket
import struct
import threading
import time
from typing import Any

import pytest
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

import stewart

SUBPROTOCOL = "foxglove.sdk.v1"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _connect(port: int) -> ClientConnection:
    """Connect once the server listens (it starts in the run's thread)."""
    deadline = time.monotonic() + 60
    while True:
        try:
            return connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=10)  # type: ignore[list-item]
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)


def _channels(ws: ClientConnection) -> tuple[bool, dict[str, dict[str, Any]]]:
    """serverInfo seen, and the advertised channels by topic."""
    server_info, channels = False, dict[str, dict[str, Any]]()
    while not {"/tf", "/scene", "/state"} <= channels.keys():
        frame = ws.recv(timeout=60)
        if not isinstance(frame, str):
            continue
        op = json.loads(frame)
        if op["op"] == "serverInfo":
            server_info = True
        elif op["op"] == "advertise":
            channels.update({c["topic"]: c for c in op["channels"]})
    return server_info, channels


def test_a_client_receives_the_runs_transforms() -> None:
    port = _free_port()
    ended: dict[str, Any] = {}

    def serve() -> None:
        try:
            ended["run"] = stewart.simulate(
                duration=0.2, live={"port": port, "speed": 0, "wait_for_client": True}
            )
        except BaseException as e:  # noqa: BLE001 - the test thread reports it
            ended["error"] = e

    # a daemon: a failed assertion must not leave pytest waiting for a run that waits for a client
    worker = threading.Thread(target=serve, daemon=True)
    worker.start()
    received: list[tuple[int, Any]] = []
    with _connect(port) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        server_info, channels = _channels(ws)
        assert server_info
        tf = channels["/tf"]
        assert (tf["encoding"], tf["schemaName"], tf["schemaEncoding"]) == (
            "protobuf",
            "foxglove.FrameTransforms",
            "protobuf",
        )
        schema = Schema(id=1, name=tf["schemaName"], encoding="protobuf", data=base64.b64decode(tf["schema"]))
        decode = DecoderFactory().decoder_for("protobuf", schema)
        assert decode is not None
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 3, "channelId": tf["id"]}]}))
        try:
            while True:
                frame = ws.recv(timeout=120)
                if isinstance(frame, bytes) and frame[0] == 0x01:
                    subscription, log_time = struct.unpack_from("<IQ", frame, 1)
                    assert subscription == 3
                    received.append((log_time, decode(frame[13:])))
        except ConnectionClosed:
            pass  # the server stops at the end of the run: the clients see it close
    worker.join(timeout=60)
    assert not worker.is_alive()
    assert "error" not in ended, ended
    run: stewart.Run = ended["run"]

    # the server may drop messages for a client that reads slower than the
    # run makes them (its queue is bounded): those received come once, in
    # order, each the run's pose at its simulated time
    assert len(run) == 101
    assert len(received) >= 50, f"only {len(received)} /tf messages"
    index = {round(t * 1e9): k for k, t in enumerate(run.time)}
    times = [log_time for log_time, _ in received]
    assert times == sorted(set(times))
    for log_time, msg in received:
        k = index[log_time]
        platform = msg.transforms[0]
        assert (platform.parent_frame_id, platform.child_frame_id) == ("world", "platform")
        p, r = platform.translation, platform.rotation
        assert [p.x, p.y, p.z] == run.position[k].tolist()
        assert [r.w, r.x, r.y, r.z] == run.quaternion[k].tolist()


def test_live_arguments_are_checked_before_the_run() -> None:
    with pytest.raises(ValueError, match="port.*0 to 65535"):
        stewart.simulate(duration=0.01, live=70000)
    for speed in [-1.0, 1e-308]:
        with pytest.raises(ValueError, match=r"speed = .*: must be 0 \(as fast as possible\) or a finite number >= 1e-6"):
            stewart.simulate(duration=0.01, live={"speed": speed})
    with pytest.raises(ValueError, match="unknown option 'sped'"):
        stewart.simulate(duration=0.01, live={"sped": 1.0})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="live: expected None, a bool, a port"):
        stewart.simulate(duration=0.01, live="8765")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="host"):
        stewart.simulate(duration=0.01, live={"host": 1})  # type: ignore[arg-type]
    # off is off: no server, the same run
    assert len(stewart.simulate(duration=0.01, live=False)) == len(stewart.simulate(duration=0.01))


def test_a_port_in_use_is_an_os_error() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(OSError, match=f"cannot serve the live view on 127.0.0.1:{port}"):
            stewart.simulate(duration=0.01, live=port)
