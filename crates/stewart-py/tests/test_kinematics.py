"""stewart.Geometry: presets, validation, inverse and forward kinematics."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from conftest import quat_from_rotvec, quat_mul, random_pose

import stewart
from stewart import Geometry, Pose

NEUTRAL_LENGTH = 1.4387  # [D&P] §5, every leg at the neutral pose


# --- presets and construction -------------------------------------------------


def test_davliakos_preset(davliakos: Geometry) -> None:
    g = davliakos
    for joints, radius in ((g.base_joints, 1.0), (g.platform_joints, 0.5)):
        assert joints.shape == (6, 3) and joints.dtype == np.float64
        np.testing.assert_allclose(np.linalg.norm(joints, axis=1), radius, rtol=1e-14)
        np.testing.assert_array_equal(joints[:, 2], 0.0)
    assert g.min_length == 1.05 and g.stroke == 0.95
    assert g.max_length == pytest.approx(2.0, abs=1e-15)
    assert isinstance(g.neutral, Pose)
    np.testing.assert_array_equal(g.neutral.position, [0.0, 0.0, 1.26])
    np.testing.assert_array_equal(g.neutral.quaternion, [1.0, 0.0, 0.0, 0.0])
    assert g.joint_limits is None
    u = g.neutral_directions
    assert u.shape == (6, 3)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, rtol=1e-14)
    assert "Geometry(min_length=1.05" in repr(g)


def test_bose_preset(bose: Geometry) -> None:
    assert bose.joint_limits == pytest.approx((math.radians(30), math.radians(30)))
    assert bose.stroke == pytest.approx(0.4)
    # mid-stroke at neutral
    np.testing.assert_allclose(bose.inverse_kinematics(bose.neutral), bose.min_length + 0.2, atol=1e-12)
    other = Geometry.preset("bose", theta_s=math.radians(12))
    assert other != bose
    # the default design angle is 5° (the [Bose] 49.91 L/min heave flow)
    assert Geometry.preset("bose", theta_s=math.radians(5)) == bose


@pytest.mark.parametrize(
    ("name", "theta_s", "match"),
    [
        ("nope", None, "invalid preset = nope"),
        ("davliakos2008", 0.2, "theta_s .* applies only to the bose preset"),
        ("bose", 0.0, r"theta_s = 0: must be in \(0, π/3\) rad"),
        ("bose", 2.0, "theta_s = 2"),
        ("bose", math.nan, "theta_s = NaN"),
    ],
)
def test_bad_preset(name: str, theta_s: float | None, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Geometry.preset(name, theta_s=theta_s)


def test_custom_geometry_equals_preset(davliakos: Geometry) -> None:
    g = Geometry(
        davliakos.base_joints.tolist(),
        davliakos.platform_joints,
        min_length=1.05,
        stroke=0.95,
        neutral=davliakos.neutral,
    )
    assert g == davliakos


def test_custom_geometry_defaults(davliakos: Geometry) -> None:
    g = Geometry(davliakos.base_joints, davliakos.platform_joints, 1.05, 0.95)
    # default neutral: level, mean leg length mid-stroke
    assert g.inverse_kinematics(g.neutral).mean() == pytest.approx(1.05 + 0.475, abs=1e-9)
    np.testing.assert_array_equal(g.neutral.quaternion, [1.0, 0.0, 0.0, 0.0])
    assert g.joint_limits is None
    g = Geometry(davliakos.base_joints, davliakos.platform_joints, 1.05, 0.95, joint_limits=[0.5, 0.6])
    assert g.joint_limits == (0.5, 0.6)


def _bad_joints(davliakos: Geometry, which: str, edit: object) -> dict[str, object]:
    a, b = davliakos.base_joints, davliakos.platform_joints
    kw: dict[str, object] = {"base_joints": a, "platform_joints": b, "min_length": 1.05, "stroke": 0.95}
    if callable(edit):
        arr = np.array(kw[which])
        edit(arr)
        kw[which] = arr
    else:
        kw[which] = edit
    return kw


def _coincide(a: np.ndarray) -> None:
    a[3] = a[1]


def _nan(a: np.ndarray) -> None:
    a[2, 0] = np.nan


@pytest.mark.parametrize(
    ("which", "edit", "match"),
    [
        ("base_joints", _coincide, r"invalid base_joints\[3\] .* coincides with base_joints\[1\]"),
        ("platform_joints", _nan, r"invalid platform_joints\[2\]\[0\] = NaN"),
        ("base_joints", np.zeros((5, 3)), r"base_joints: expected shape \(6, 3\), got \(5, 3\)"),
        ("platform_joints", np.zeros(18), r"platform_joints: expected shape \(6, 3\), got \(18,\)"),
        ("min_length", -1.0, r"invalid min_length = -1: must be finite and > 0"),
        ("stroke", 0.0, r"invalid stroke = 0"),
        ("joint_limits", [-1.0, 0.5], r"invalid joint_limits.base = -1"),
        ("joint_limits", [0.5, 4.0], r"invalid joint_limits.platform = 4"),
        ("joint_limits", [0.5], r"joint_limits: expected shape \(2,\)"),
    ],
)
def test_bad_geometry_raises_value_error(davliakos: Geometry, which: str, edit: object, match: str) -> None:
    kw = _bad_joints(davliakos, which, edit)
    with pytest.raises(ValueError, match=match):
        Geometry(**kw)  # type: ignore[arg-type]


def test_singular_layout_raises_value_error() -> None:
    line = [[0.1 * k, 0.0, 0.0] for k in range(6)]
    with pytest.raises(ValueError, match="singular"):
        Geometry(line, line, 1.0, 1.0)


def test_non_finite_neutral_is_impossible() -> None:
    # a Pose cannot hold NaN, so a Geometry's neutral pose is always finite
    with pytest.raises(ValueError, match="position"):
        Pose([math.nan, 0, 1])


def test_wrong_argument_types(davliakos: Geometry) -> None:
    with pytest.raises(TypeError):
        davliakos.inverse_kinematics([0.0, 0.0, 1.26])  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        Geometry(davliakos.base_joints, davliakos.platform_joints, 1.05, 0.95, neutral=[0, 0, 1.26])  # type: ignore[arg-type]


# --- inverse kinematics, Jacobian, rates, statics -----------------------------


def test_inverse_kinematics_at_neutral(davliakos: Geometry) -> None:
    lengths = davliakos.inverse_kinematics(davliakos.neutral)
    assert lengths.shape == (6,) and lengths.dtype == np.float64
    np.testing.assert_allclose(lengths, NEUTRAL_LENGTH, atol=5e-5)


def test_inverse_kinematics_is_leg_vector_norm(davliakos: Geometry, rng: np.random.Generator) -> None:
    pose = random_pose(rng)
    legs = pose.position + davliakos.platform_joints @ pose.rotation_matrix().T - davliakos.base_joints
    np.testing.assert_allclose(davliakos.inverse_kinematics(pose), np.linalg.norm(legs, axis=1), rtol=1e-14)


def _moved(pose: Pose, delta: np.ndarray) -> Pose:
    """`pose` translated by delta[:3] and rotated by exp([delta[3:]]×) on the left."""
    q = quat_mul(quat_from_rotvec(delta[3:]), pose.quaternion)
    return Pose(pose.position + delta[:3], q / np.linalg.norm(q))


def test_jacobian_matches_finite_differences(davliakos: Geometry, rng: np.random.Generator) -> None:
    for _ in range(5):
        pose = random_pose(rng)
        j = davliakos.jacobian(pose)
        assert j.shape == (6, 6) and j.dtype == np.float64 and j.flags.c_contiguous
        h = 1e-6
        numeric = np.empty((6, 6))
        for k in range(6):
            d = np.zeros(6)
            d[k] = h
            numeric[:, k] = (
                davliakos.inverse_kinematics(_moved(pose, d)) - davliakos.inverse_kinematics(_moved(pose, -d))
            ) / (2 * h)
        np.testing.assert_allclose(j, numeric, atol=1e-8)


def test_leg_rates_and_statics(davliakos: Geometry, rng: np.random.Generator) -> None:
    pose = random_pose(rng)
    j = davliakos.jacobian(pose)
    twist = np.array([0.1, 0.2, -0.3, 0.4, -0.5, 0.6])
    rates = davliakos.leg_rates(pose, twist)
    assert rates.shape == (6,) and rates.dtype == np.float64
    np.testing.assert_allclose(rates, j @ twist, atol=1e-14)
    forces = [100.0, -200.0, 300.0, 50.0, 0.0, -10.0]
    wrench = davliakos.statics(pose, forces)
    assert wrench.shape == (6,) and wrench.dtype == np.float64
    np.testing.assert_allclose(wrench, j.T @ forces, atol=1e-10)
    # virtual work: F·l̇ = wrench·twist
    assert np.dot(forces, rates) == pytest.approx(np.dot(wrench, twist), abs=1e-10)
    # leg rates are the time derivative of the lengths along the twist
    h = 1e-7
    numeric = (davliakos.inverse_kinematics(_moved(pose, h * twist)) - davliakos.inverse_kinematics(_moved(pose, -h * twist))) / (
        2 * h
    )
    np.testing.assert_allclose(rates, numeric, atol=1e-7)


@pytest.mark.parametrize(
    ("method", "name"),
    [("leg_rates", "twist"), ("statics", "forces")],
)
def test_rates_and_statics_validate(davliakos: Geometry, method: str, name: str) -> None:
    f = getattr(davliakos, method)
    with pytest.raises(ValueError, match=rf"{name}: expected shape \(6,\), got \(3,\)"):
        f(davliakos.neutral, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=rf"{name}: element 4 is NaN"):
        f(davliakos.neutral, [0.0, 0.0, 0.0, 0.0, math.nan, 0.0])


def test_condition_number(davliakos: Geometry, rng: np.random.Generator) -> None:
    pose = random_pose(rng)
    c = davliakos.condition_number(pose)
    assert 1.0 < c < 100.0
    assert c == pytest.approx(np.linalg.cond(davliakos.jacobian(pose)), rel=1e-10)


# --- joint angles and limits --------------------------------------------------


def test_joint_angles(bose: Geometry) -> None:
    base, platform = bose.joint_angles(bose.neutral)
    for a in (base, platform):
        assert a.shape == (6,) and a.dtype == np.float64
        np.testing.assert_allclose(a, 0.0, atol=1e-7)
    tilted = Pose.from_rpy(bose.neutral.position, [0.2, 0.0, 0.0])
    base, platform = bose.joint_angles(tilted)
    assert np.all(platform > 0.0) and np.all(base >= 0.0)


def test_check_limits_passes_inside(davliakos: Geometry, bose: Geometry) -> None:
    davliakos.check_limits(davliakos.neutral)
    bose.check_limits(bose.neutral)


def test_check_limits_stroke(davliakos: Geometry) -> None:
    with pytest.raises(stewart.LimitError, match="outside the stroke") as info:
        davliakos.check_limits(Pose([0.0, 0.0, 2.5]))
    e = info.value
    assert isinstance(e, stewart.StewartError)
    assert e.kind == "stroke" and e.leg == 0
    assert e.bounds[0] == 1.05 and e.bounds[1] == pytest.approx(2.0)
    assert e.value == pytest.approx(davliakos.inverse_kinematics(Pose([0.0, 0.0, 2.5]))[0])
    with pytest.raises(stewart.LimitError) as info:
        davliakos.check_limits(Pose([0.0, 0.0, 0.5]))
    assert info.value.kind == "stroke" and info.value.value < 1.05


def test_check_limits_joint_angle(bose: Geometry) -> None:
    # a 0.45 rad roll keeps every leg inside its stroke but bends a platform joint past 30°
    pose = Pose.from_rpy(bose.neutral.position, [0.45, 0.0, 0.0])
    assert np.all((bose.inverse_kinematics(pose) >= bose.min_length) & (bose.inverse_kinematics(pose) <= bose.max_length))
    with pytest.raises(stewart.LimitError, match="joint angle") as info:
        bose.check_limits(pose)
    e = info.value
    assert e.kind == "platform_joint"
    assert e.bounds[0] == 0.0 and e.bounds[1] == pytest.approx(math.radians(30))
    assert e.value == pytest.approx(bose.joint_angles(pose)[1][e.leg])
    assert e.value > math.radians(30)


# --- forward kinematics -------------------------------------------------------


def test_forward_kinematics_neutral_lengths(davliakos: Geometry) -> None:
    pose = davliakos.forward_kinematics([NEUTRAL_LENGTH] * 6)
    assert isinstance(pose, Pose)
    np.testing.assert_allclose(pose.position, [0.0, 0.0, 1.26], atol=1e-4)
    np.testing.assert_allclose(pose.position[:2], 0.0, atol=1e-12)
    np.testing.assert_allclose(pose.quaternion, [1.0, 0.0, 0.0, 0.0], atol=1e-12)


def test_forward_kinematics_round_trip(davliakos: Geometry, rng: np.random.Generator) -> None:
    for _ in range(50):
        pose = random_pose(rng)
        lengths = davliakos.inverse_kinematics(pose)
        back = davliakos.forward_kinematics(lengths)
        np.testing.assert_allclose(back.position, pose.position, atol=1e-10)
        np.testing.assert_allclose(back.rotation_matrix(), pose.rotation_matrix(), atol=1e-10)
        np.testing.assert_allclose(davliakos.inverse_kinematics(back), lengths, atol=1e-12)


def test_forward_kinematics_info(davliakos: Geometry, rng: np.random.Generator) -> None:
    exact = davliakos.inverse_kinematics(davliakos.neutral)
    s = davliakos.forward_kinematics_info(exact)
    assert isinstance(s, stewart.FkSolution)
    assert s.iterations == 0 and s.residual <= 1e-12 and math.isnan(s.pivot_ratio)
    assert s.pose == davliakos.neutral
    pose = random_pose(rng)
    s = davliakos.forward_kinematics_info(davliakos.inverse_kinematics(pose), guess=davliakos.neutral, tolerance=1e-9)
    assert 1 <= s.iterations <= 50 and s.residual <= 1e-9 and 1.0 <= s.pivot_ratio < 1e8
    assert isinstance(s.iterations, int) and isinstance(s.residual, float)
    assert repr(s).startswith("FkSolution(pose=Pose(")


def test_forward_kinematics_warm_start(davliakos: Geometry, rng: np.random.Generator) -> None:
    pose = random_pose(rng)
    near = Pose(pose.position + [1e-4, 0.0, 0.0], pose.quaternion)
    lengths = davliakos.inverse_kinematics(pose)
    warm = davliakos.forward_kinematics_info(lengths, guess=near)
    cold = davliakos.forward_kinematics_info(lengths)
    assert warm.iterations <= cold.iterations
    np.testing.assert_allclose(warm.pose.position, pose.position, atol=1e-10)


def test_forward_kinematics_unreachable_lengths(davliakos: Geometry) -> None:
    with pytest.raises(stewart.ConvergenceError, match="did not converge in 50 iterations") as info:
        davliakos.forward_kinematics([0.05] * 6)
    assert info.value.iterations == 50 and info.value.residual > 0.1
    assert isinstance(info.value, stewart.StewartError)


def test_forward_kinematics_iteration_cap(davliakos: Geometry) -> None:
    far = davliakos.inverse_kinematics(Pose.from_euler_zyz([0.2, 0.1, 1.3], [0.3, 0.4, 0.2]))
    with pytest.raises(stewart.ConvergenceError) as info:
        davliakos.forward_kinematics(far, max_iterations=1)
    assert info.value.iterations == 1
    with pytest.raises(stewart.ConvergenceError) as info:
        davliakos.forward_kinematics(far, max_iterations=0)
    assert info.value.iterations == 0


def test_forward_kinematics_singular_start(davliakos: Geometry) -> None:
    # platform in the base plane: every leg horizontal, so J has zero columns
    with pytest.raises(stewart.SingularityError, match="singular Jacobian") as info:
        davliakos.forward_kinematics([NEUTRAL_LENGTH] * 6, guess=Pose([0.0, 0.0, 0.0]))
    assert info.value.iterations == 0 and info.value.pivot_ratio == math.inf
    assert isinstance(info.value, stewart.StewartError)


@pytest.mark.parametrize(
    ("lengths", "match"),
    [
        ([1.4, 1.4, math.nan, 1.4, 1.4, 1.4], "L3 length is NaN"),
        ([1.4, 1.4, 1.4, -1.0, 1.4, 1.4], "L4 length is -1"),
        ([1.4, 1.4, 1.4, 1.4, 1.4, 0.0], "L6 length is 0"),
        ([1.4, 1.4, 1.4, 1.4, 1.4, math.inf], "L6 length is inf"),
        ([1.4] * 5, r"lengths: expected shape \(6,\), got \(5,\)"),
        ([[1.4] * 6] * 2, r"lengths: expected shape \(6,\), got \(2, 6\)"),
    ],
)
def test_forward_kinematics_bad_lengths(davliakos: Geometry, lengths: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        davliakos.forward_kinematics(lengths)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=match):
        davliakos.forward_kinematics_info(lengths)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"tolerance": 0.0}, "invalid tolerance = 0: must be finite and > 0"),
        ({"tolerance": -1e-9}, "invalid tolerance = -0.000000001"),
        ({"tolerance": math.nan}, "invalid tolerance = NaN"),
        ({"max_iterations": -1}, "max_iterations: is -1"),
        # a solve that has not converged in 10,000 updates will not: a bound keeps every call brief
        ({"max_iterations": 10_001}, "invalid max_iterations = 10001: must be at most 10000"),
        ({"max_iterations": 2**32 - 1}, "invalid max_iterations = 4294967295"),
    ],
)
def test_forward_kinematics_bad_options(davliakos: Geometry, kw: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        davliakos.forward_kinematics([NEUTRAL_LENGTH] * 6, **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=match):
        davliakos.forward_kinematics_many([[NEUTRAL_LENGTH] * 6], **kw)  # type: ignore[arg-type]


def _trajectory(geometry: Geometry, n: int) -> tuple[np.ndarray, list[Pose]]:
    """Lengths and poses of [D&P] eq. 23-like motion sampled n times."""
    t = np.linspace(0.0, 3.3, n)
    w = 2 * np.pi * 0.3 * t
    poses = [
        Pose.from_euler_zyz(
            [0.1 * math.sin(wk), 0.1 * math.cos(wk) - 0.1, 1.26 + 0.05 * math.sin(wk)],
            np.radians([10 * math.cos(wk), 30 * math.sin(wk), 30 * math.sin(wk)]),
        )
        for wk in w
    ]
    return np.array([geometry.inverse_kinematics(p) for p in poses]), poses


def test_forward_kinematics_many(davliakos: Geometry) -> None:
    lengths, poses = _trajectory(davliakos, 40)
    lengths[17] = 0.05  # no pose realises this row
    lengths[25, 3] = math.nan
    positions, quaternions, converged = davliakos.forward_kinematics_many(lengths)
    assert positions.shape == (40, 3) and positions.dtype == np.float64 and positions.flags.c_contiguous
    assert quaternions.shape == (40, 4) and quaternions.dtype == np.float64 and quaternions.flags.c_contiguous
    assert converged.shape == (40,) and converged.dtype == np.bool_
    bad = [17, 25]
    assert not converged[bad].any()
    assert np.isnan(positions[bad]).all() and np.isnan(quaternions[bad]).all()
    good = np.setdiff1d(np.arange(40), bad)
    assert converged[good].all()
    for k in good:
        np.testing.assert_allclose(positions[k], poses[k].position, atol=1e-10)
        # q and -q are the same rotation; compare rotations
        got = Pose(positions[k], quaternions[k]).rotation_matrix()
        np.testing.assert_allclose(got, poses[k].rotation_matrix(), atol=1e-10)


def test_forward_kinematics_many_matches_single_calls(davliakos: Geometry, rng: np.random.Generator) -> None:
    poses = [random_pose(rng) for _ in range(10)]
    lengths = [davliakos.inverse_kinematics(p).tolist() for p in poses]  # a list of lists
    positions, quaternions, converged = davliakos.forward_kinematics_many(lengths, warm_start=False)
    assert converged.all()
    for k, lk in enumerate(lengths):
        single = davliakos.forward_kinematics(lk)
        np.testing.assert_array_equal(positions[k], single.position)
        np.testing.assert_array_equal(quaternions[k], single.quaternion)


def test_forward_kinematics_many_layouts(davliakos: Geometry) -> None:
    lengths, _ = _trajectory(davliakos, 12)
    want = davliakos.forward_kinematics_many(lengths)
    for layout in (np.asfortranarray(lengths), np.repeat(lengths, 2, axis=0)[::2]):
        got = davliakos.forward_kinematics_many(layout)
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)


def test_forward_kinematics_many_empty(davliakos: Geometry) -> None:
    positions, quaternions, converged = davliakos.forward_kinematics_many(np.empty((0, 6)))
    assert positions.shape == (0, 3) and quaternions.shape == (0, 4) and converged.shape == (0,)


@pytest.mark.parametrize(
    ("lengths", "match"),
    [
        (np.full(6, 1.4), r"lengths: expected shape \(N, 6\), got \(6,\)"),
        (np.full((3, 5), 1.4), r"lengths: expected shape \(N, 6\), got \(3, 5\)"),
        (np.full((2, 3, 6), 1.4), r"lengths: expected shape \(N, 6\), got \(2, 3, 6\)"),
    ],
)
def test_forward_kinematics_many_bad_shapes(davliakos: Geometry, lengths: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        davliakos.forward_kinematics_many(lengths)


def test_forward_kinematics_many_releases_the_gil(davliakos: Geometry) -> None:
    lengths, _ = _trajectory(davliakos, 100)
    # alternate two distant rows so that every row needs a few Newton steps
    lengths = np.tile(lengths[[0, 50]], (100_000, 1))
    done = threading.Event()
    spent: list[float] = []

    def solve() -> None:
        start = time.perf_counter()
        davliakos.forward_kinematics_many(lengths)
        spent.append(time.perf_counter() - start)
        done.set()

    worker = threading.Thread(target=solve)
    ticks = 0
    worker.start()
    last = time.perf_counter()
    longest_gap = 0.0
    while not done.is_set():
        now = time.perf_counter()
        longest_gap = max(longest_gap, now - last)
        last = now
        ticks += 1
    worker.join()
    if spent[0] < 0.1:
        pytest.skip(f"the batch took only {spent[0]:.3f} s: too short to observe")
    # with the GIL held for the whole solve, this thread would stall for all of it
    assert longest_gap < 0.5 * spent[0], (longest_gap, spent[0], ticks)


@pytest.mark.parametrize("length", [1e308, 1e7, 1.7976931348623157e308])
def test_forward_kinematics_refuses_lengths_out_of_range(davliakos: Geometry, length: float) -> None:
    with pytest.raises(ValueError, match="L1 length is .* at most 1e6 m"):
        davliakos.forward_kinematics_info([length] * 6)
    positions, quaternions, converged = davliakos.forward_kinematics_many([[length] * 6, [NEUTRAL_LENGTH] * 6])
    assert converged.tolist() == [False, True]
    assert np.isnan(positions[0]).all() and np.isnan(quaternions[0]).all()
    assert np.isfinite(positions[1]).all()


def test_forward_kinematics_refuses_lengths_out_of_reach(davliakos: Geometry) -> None:
    # L1 and L4 join joints 1.86 m apart on the base and 0.95 m on the platform
    lengths = [1.4, 1.4, 1.4, 4.5, 1.4, 1.4]
    with pytest.raises(ValueError, match="L1 and L4 differ by 3.1"):
        davliakos.forward_kinematics(lengths)


def test_forward_kinematics_many_warm_start_is_the_physical_assembly(
    davliakos: Geometry, rng: np.random.Generator
) -> None:
    # unrelated in-stroke rows, each warm-started from the last converged one
    lengths = rng.uniform(davliakos.min_length, davliakos.max_length, size=(1000, 6))
    positions, quaternions, converged = davliakos.forward_kinematics_many(lengths, warm_start=True)
    assert converged.sum() > 100
    base_z = np.mean([a[2] for a in davliakos.base_joints])
    centre = np.mean(davliakos.platform_joints, axis=0)
    for k in np.flatnonzero(converged):
        pose = Pose(positions[k], quaternions[k])
        rotation = pose.rotation_matrix()
        assert (pose.position + rotation @ centre)[2] > base_z, f"row {k}: below the base"
        assert rotation[2, 2] > 0.0, f"row {k}: platform turned over"
        np.testing.assert_allclose(davliakos.inverse_kinematics(pose), lengths[k], atol=1e-9)
