"""stewart.Pose: construction, validation, conversions, Euler angles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import ArrayLike
from conftest import quat_from_rotvec, rot_x, rot_y, rot_z

from stewart import Pose


def test_defaults_shapes_and_dtypes() -> None:
    p = Pose([0.1, -0.2, 1.3])
    assert p.position.shape == (3,) and p.position.dtype == np.float64
    assert p.quaternion.shape == (4,) and p.quaternion.dtype == np.float64
    np.testing.assert_array_equal(p.position, [0.1, -0.2, 1.3])
    np.testing.assert_array_equal(p.quaternion, [1.0, 0.0, 0.0, 0.0])
    r = p.rotation_matrix()
    assert r.shape == (3, 3) and r.dtype == np.float64 and r.flags.c_contiguous
    np.testing.assert_array_equal(r, np.eye(3))


@pytest.mark.parametrize(
    "position",
    [[0, 0, 1], (0.0, 0.0, 1.0), np.array([0, 0, 1]), np.array([0, 0, 1], dtype=np.float32), np.zeros((2, 3))[0] + [0, 0, 1]],
)
def test_accepts_array_likes(position: ArrayLike) -> None:
    np.testing.assert_array_equal(Pose(position).position, [0.0, 0.0, 1.0])


def test_quaternion_order_is_wxyz() -> None:
    # 90° about z: (w, x, y, z) = (cos 45°, 0, 0, sin 45°)
    h = math.sqrt(0.5)
    p = Pose([0, 0, 0], [h, 0, 0, h])
    np.testing.assert_allclose(p.rotation_matrix(), rot_z(math.pi / 2), atol=1e-15)
    np.testing.assert_allclose(p.quaternion, [h, 0, 0, h], rtol=1e-15)


def test_quaternion_is_normalised_within_tolerance() -> None:
    p = Pose([0, 0, 0], [1 + 1e-8, 0, 0, 0])
    assert np.linalg.norm(p.quaternion) == pytest.approx(1.0, abs=1e-15)


def test_arrays_are_copies() -> None:
    p = Pose([0.0, 0.0, 1.0])
    a = p.position
    a[0] = 5.0
    assert p.position[0] == 0.0


def test_is_immutable_and_comparable() -> None:
    p = Pose([0.0, 0.0, 1.0])
    with pytest.raises(AttributeError):
        p.position = np.zeros(3)  # type: ignore[misc]
    assert p == Pose([0.0, 0.0, 1.0])
    assert p != Pose([0.0, 0.0, 1.1])
    with pytest.raises(TypeError):
        hash(p)


def test_repr_round_trips() -> None:
    p = Pose.from_euler_zyz([0.01, -0.02, 1.27], [0.3, -0.4, 0.1])
    text = repr(p)
    assert text.startswith("Pose(position=[")
    assert eval(text, {"Pose": Pose}) == p


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([0.0, 0.0],), r"position: expected shape \(3,\), got \(2,\)"),
        ((np.zeros((1, 3)),), r"position: expected shape \(3,\), got \(1, 3\)"),
        ((1.0,), r"position: expected shape \(3,\), got \(\)"),
        (([math.nan, 0.0, 1.0],), r"position\[0\] = NaN"),
        (([0.0, math.inf, 1.0],), r"position\[1\] = inf"),
        (([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]), r"quaternion: expected shape \(4,\)"),
        (([0.0, 0.0, 1.0], [1.0, 1.0, 0.0, 0.0]), r"quaternion .* expected a unit quaternion \(w, x, y, z\)"),
        (([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]), r"quaternion"),
        (([0.0, 0.0, 1.0], [math.nan, 0.0, 0.0, 0.0]), r"quaternion\[0\]"),
        (("abc",), r"position: cannot be read as an array of floats"),
    ],
)
def test_bad_construction_raises_value_error(args: tuple[object, ...], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Pose(*args)  # type: ignore[arg-type]


def test_non_numeric_raises_type_error() -> None:
    with pytest.raises(TypeError, match="position"):
        Pose({})  # type: ignore[arg-type]


def test_euler_zyz_is_rz_ry_rz() -> None:
    angles = [0.3, 0.5, -0.2]
    p = Pose.from_euler_zyz([1, 2, 3], angles)
    np.testing.assert_array_equal(p.position, [1, 2, 3])
    np.testing.assert_allclose(p.rotation_matrix(), rot_z(0.3) @ rot_y(0.5) @ rot_z(-0.2), atol=1e-15)


def test_rpy_is_rx_ry_rz() -> None:
    p = Pose.from_rpy([0, 0, 1], [0.2, -0.3, 0.5])
    np.testing.assert_allclose(p.rotation_matrix(), rot_x(0.2) @ rot_y(-0.3) @ rot_z(0.5), atol=1e-15)


def test_rotation_matrix_matches_quaternion() -> None:
    theta = np.array([0.3, -0.2, 0.4])
    p = Pose([0, 0, 0], quat_from_rotvec(theta))
    # Rodrigues
    angle = np.linalg.norm(theta)
    k = theta / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    want = np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx
    np.testing.assert_allclose(p.rotation_matrix(), want, atol=1e-15)


@pytest.mark.parametrize("angles", [[0.3, 0.5, -0.2], [-2.0, 1.2, 2.5], [0.1, 2.9, -3.0]])
def test_euler_zyz_round_trip_principal_branch(angles: list[float]) -> None:
    back = Pose.from_euler_zyz([0, 0, 0], angles).to_euler_zyz()
    assert back.shape == (3,) and back.dtype == np.float64
    np.testing.assert_allclose(back, angles, atol=1e-12)


def test_euler_zyz_negative_q() -> None:
    p = Pose.from_euler_zyz([0, 0, 0], [0.2, -0.3, 0.1])
    # principal branch: (p + π, −q, r + π), wrapped into (−π, π]
    np.testing.assert_allclose(p.to_euler_zyz(), [0.2 - math.pi, 0.3, 0.1 - math.pi], atol=1e-12)
    # continuous branch next to a previous sample
    np.testing.assert_allclose(p.to_euler_zyz(previous=[0.2, -0.29, 0.1]), [0.2, -0.3, 0.1], atol=1e-12)


def test_euler_zyz_gimbal_puts_rotation_in_p() -> None:
    np.testing.assert_allclose(Pose.from_euler_zyz([0, 0, 0], [0.4, 0.0, 0.3]).to_euler_zyz(), [0.7, 0.0, 0.0], atol=1e-12)


def test_euler_zyz_continuous_through_q_zero() -> None:
    # [D&P] eq. 23b: q = 30° sin(2π 0.3 t) crosses zero; extraction with history follows it
    previous = None
    for t in np.arange(0.01, 4.0, 0.01):
        w = 2 * math.pi * 0.3 * t
        want = np.radians([10 * math.cos(w), 30 * math.sin(w), 30 * math.sin(w)])
        got = Pose.from_euler_zyz([0, 0, 1.26], want).to_euler_zyz(previous)
        np.testing.assert_allclose(got, want, atol=1e-9)
        previous = got


@pytest.mark.parametrize("angles", [[0.2, -0.3, 0.5], [-1.0, 1.2, 3.0], [0.0, 0.0, 0.0]])
def test_rpy_round_trip(angles: list[float]) -> None:
    back = Pose.from_rpy([0, 0, 0], angles).to_rpy()
    assert back.shape == (3,) and back.dtype == np.float64
    np.testing.assert_allclose(back, angles, atol=1e-12)


@pytest.mark.parametrize("ctor", [Pose.from_euler_zyz, Pose.from_rpy])
def test_euler_constructors_validate(ctor: object) -> None:
    with pytest.raises(ValueError, match=r"angles: element 1 is NaN"):
        ctor([0, 0, 1], [0, math.nan, 0])  # type: ignore[operator]
    with pytest.raises(ValueError, match=r"angles: expected shape \(3,\)"):
        ctor([0, 0, 1], [0, 0])  # type: ignore[operator]
    with pytest.raises(ValueError, match=r"position: expected shape \(3,\)"):
        ctor([0, 1], [0, 0, 0])  # type: ignore[operator]


def test_to_euler_zyz_validates_previous() -> None:
    p = Pose([0, 0, 1])
    with pytest.raises(ValueError, match=r"previous: expected shape \(3,\)"):
        p.to_euler_zyz([0.0, 0.0])
    with pytest.raises(ValueError, match=r"previous: element 2 is inf"):
        p.to_euler_zyz([0.0, 0.0, math.inf])
