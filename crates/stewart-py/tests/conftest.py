"""Shared fixtures and small numpy helpers for the Python API tests."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
import pytest

import stewart


@pytest.fixture(scope="session")
def davliakos() -> stewart.Geometry:
    return stewart.Geometry.preset("davliakos2008")


@pytest.fixture(scope="session")
def bose() -> stewart.Geometry:
    return stewart.Geometry.preset("bose")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20080708)


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_from_rotvec(theta: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of the rotation vector `theta`."""
    angle = float(np.linalg.norm(theta))
    if angle == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = theta / angle
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (w, x, y, z) quaternions."""
    aw, av = a[0], a[1:]
    bw, bv = b[0], b[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def random_pose(rng: np.random.Generator, max_angle: float = np.radians(30)) -> stewart.Pose:
    """|x|, |y| <= 0.2 m, |z - 1.26| <= 0.1 m, rotation angle <= max_angle about a random axis."""
    position = np.array([0.0, 0.0, 1.26]) + rng.uniform(-1, 1, 3) * [0.2, 0.2, 0.1]
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0, max_angle)
    return stewart.Pose(position, quat_from_rotvec(angle * axis))


def ticks_while(work: Callable[[], object]) -> tuple[int, float]:
    """Run `work` while another Python thread counts 1 ms ticks: (ticks, wall time [s]).
    A call that held the GIL would stall the ticker for as long as it runs."""
    ticks = 0
    stop = threading.Event()

    def tick() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    thread = threading.Thread(target=tick)
    thread.start()
    start = time.perf_counter()
    try:
        work()
    finally:
        elapsed = time.perf_counter() - start
        stop.set()
        thread.join()
    return ticks, elapsed
