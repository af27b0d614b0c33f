"""Native extension of the `stewart` package; import `stewart` instead."""

from typing import final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "__version__",
    "StewartError",
    "ConvergenceError",
    "SingularityError",
    "LimitError",
    "Pose",
    "Geometry",
    "FkSolution",
]

__version__: str

_F64 = NDArray[np.float64]

class StewartError(Exception):
    """Base class of the errors raised by stewart's algorithms (bad arguments raise ValueError)."""

class ConvergenceError(StewartError):
    """Forward kinematics did not converge; attributes `iterations` (int) and `residual` (largest |length residual| [m])."""

    iterations: int
    residual: float

class SingularityError(StewartError):
    """Forward kinematics met a singular Jacobian; attributes `iterations` (int) and `pivot_ratio` (LU pivot ratio, inf when a pivot vanished)."""

    iterations: int
    pivot_ratio: float

class LimitError(StewartError):
    """A pose breaks a mechanical limit; attributes `leg` (0..5), `kind` ('stroke', 'base_joint' or 'platform_joint'), `value` (length [m] or angle [rad]) and `bounds` ((lower, upper), same unit)."""

    leg: int
    kind: str
    value: float
    bounds: tuple[float, float]

@final
class Pose:
    """Pose of the platform: position of its centre of mass in the world frame
    W [m] and orientation as a unit quaternion (w, x, y, z) rotating platform
    coordinates into W. Immutable.

    `Pose(position, quaternion=(1, 0, 0, 0))`: `position` has shape (3,);
    `quaternion` (4,) in (w, x, y, z) order must be finite and within 1e-6 of
    unit norm (it is then normalised); anything else raises ValueError.
    """

    def __new__(cls, position: ArrayLike, quaternion: ArrayLike | None = None) -> Pose: ...
    @staticmethod
    def from_euler_zyz(position: ArrayLike, angles: ArrayLike) -> Pose:
        """Pose from Z-Y-Z Euler angles `[p, q, r]` [rad]:
        `R = Rz(p)·Ry(q)·Rz(r)` ([D&P] eq. C.2).
        """
    @staticmethod
    def from_rpy(position: ArrayLike, angles: ArrayLike) -> Pose:
        """Pose from roll-pitch-yaw `[roll, pitch, yaw]` [rad]:
        `R = Rx(roll)·Ry(pitch)·Rz(yaw)` ([Bose] eq. 5).
        """
    @property
    def position(self) -> _F64:
        """Centre-of-mass position in W [m], shape (3,)."""
    @property
    def quaternion(self) -> _F64:
        """Unit quaternion (w, x, y, z), shape (4,)."""
    def rotation_matrix(self) -> _F64:
        """Rotation matrix R (platform → world), shape (3, 3)."""
    def to_euler_zyz(self, previous: ArrayLike | None = None) -> _F64:
        """Z-Y-Z Euler angles `[p, q, r]` [rad], shape (3,).

        Without `previous`: the principal branch q ∈ [0, π], p, r ∈ (−π, π];
        at q = 0 (or π) the whole rotation about z goes into p and r = 0.
        With `previous` (the angles of the preceding sample): of the two
        equivalent branches (p, q, r) and (p + π, −q, r + π), each unwrapped to
        within π of `previous`, the closer one, so a trajectory whose q changes
        sign stays continuous.
        """
    def to_rpy(self) -> _F64:
        """Roll-pitch-yaw `[roll, pitch, yaw]` [rad], shape (3,), with
        pitch ∈ [−π/2, π/2]; at |pitch| = π/2 the rotation about the common
        axis goes into yaw.
        """
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class FkSolution:
    """A converged forward-kinematics solution and how it was reached."""

    @property
    def pose(self) -> Pose:
        """The pose that realises the lengths."""
    @property
    def iterations(self) -> int:
        """Newton updates taken."""
    @property
    def residual(self) -> float:
        """Largest |length residual| at `pose` [m]."""
    @property
    def pivot_ratio(self) -> float:
        """LU pivot ratio of the last Jacobian factorised: a cheap conditioning
        indicator (NaN when no factorisation was needed); see
        `Geometry.condition_number` for the 2-norm value.
        """

@final
class Geometry:
    """Validated, immutable joint layout of a six-leg platform.

    `Geometry(base_joints, platform_joints, min_length, stroke, neutral=None,
    joint_limits=None)`:

    - `base_joints`: (6, 3) joint positions `a_i` in the world frame W [m];
    - `platform_joints`: (6, 3) joint positions `b_i` in the platform frame P
      (origin at the centre of mass) [m];
    - `min_length`: leg length with the piston fully retracted [m];
    - `stroke`: piston stroke [m];
    - `neutral`: the home Pose (cold start of forward kinematics, reference of
      the joint angles); None places the platform level above the base where
      the mean leg length is mid-stroke;
    - `joint_limits`: (base, platform) largest joint angles [rad], or None.

    An invalid layout (coincident or non-finite joints, non-positive lengths,
    a singular layout) raises ValueError naming the field and value.
    """

    def __new__(
        cls,
        base_joints: ArrayLike,
        platform_joints: ArrayLike,
        min_length: float,
        stroke: float,
        neutral: Pose | None = None,
        joint_limits: ArrayLike | None = None,
    ) -> Geometry: ...
    @staticmethod
    def preset(name: str, theta_s: float | None = None) -> Geometry:
        """A preset by name: "davliakos2008" ([D&P] §5) or "bose" ([Bose]) with
        design angle `theta_s` [rad] (default 10°, in (0, π/3)). An unknown
        name, or `theta_s` given to davliakos2008, raises ValueError.
        """
    @property
    def base_joints(self) -> _F64:
        """Base joints `a_i` in W [m], shape (6, 3)."""
    @property
    def platform_joints(self) -> _F64:
        """Platform joints `b_i` in P [m], shape (6, 3)."""
    @property
    def min_length(self) -> float:
        """Fully retracted leg length [m]."""
    @property
    def stroke(self) -> float:
        """Piston stroke [m]."""
    @property
    def max_length(self) -> float:
        """Fully extended leg length, `min_length + stroke` [m]."""
    @property
    def neutral(self) -> Pose:
        """The home pose: cold start of forward kinematics and reference of the
        joint angles.
        """
    @property
    def neutral_directions(self) -> _F64:
        """Unit leg directions at the neutral pose, in W, shape (6, 3): the
        joint arms the joint angles are measured from.
        """
    @property
    def joint_limits(self) -> tuple[float, float] | None:
        """Largest joint angles (base, platform) [rad], or None when the
        geometry has no joint-angle limits.
        """
    def inverse_kinematics(self, pose: Pose) -> _F64:
        """Leg lengths `l_i = |p + R b_i − a_i|` at `pose` [m], shape (6,)."""
    def jacobian(self, pose: Pose) -> _F64:
        """The twist Jacobian J at `pose`, shape (6, 6), C order: `l̇ = J [v; ω]`,
        row i = `[u_iᵀ, ((R b_i) × u_i)ᵀ]`, with v and ω in W.
        """
    def leg_rates(self, pose: Pose, twist: ArrayLike) -> _F64:
        """Leg rates `l̇ = J [v; ω]` [m/s], shape (6,), for the twist
        `[vx, vy, vz, ωx, ωy, ωz]` (centre-of-mass velocity [m/s] and angular
        velocity [rad/s], both in W).
        """
    def statics(self, pose: Pose, forces: ArrayLike) -> _F64:
        """Wrench `[fx, fy, fz, nx, ny, nz] = Jᵀ F` on the platform, about its
        centre of mass in W [N, N m], shape (6,), from axial leg forces `F`
        [N] (positive pushes the platform away from the base).
        """
    def joint_angles(self, pose: Pose) -> tuple[_F64, _F64]:
        """Joint angles at `pose` [rad] as `(base, platform)`, each shape (6,):
        the angle between the leg axis and the joint's arm, which points along
        the neutral leg axis (fixed in W at the base, moving with R at the
        platform); zero at the neutral pose ([Bose] eq. 6).
        """
    def check_limits(self, pose: Pose) -> None:
        """Check the stroke limits `min_length ≤ l_i ≤ max_length` and, when the
        geometry has them, the joint-angle limits at `pose`. Returns None, or
        raises LimitError for the first limit broken.
        """
    def condition_number(self, pose: Pose) -> float:
        """2-norm condition number of the Jacobian at `pose` (inf at a singular
        pose). J mixes m/m and m/rad columns, so the value depends on the unit
        of length: compare poses of one platform with it.
        """
    def forward_kinematics(
        self,
        lengths: ArrayLike,
        guess: Pose | None = None,
        tolerance: float = 1e-12,
        max_iterations: int = 50,
    ) -> Pose:
        """The pose that realises the leg `lengths` [m], shape (6,).

        Newton–Raphson on SE(3) from `guess` (a Pose; default the neutral
        pose) until the largest |length residual| is at most `tolerance` [m].
        Stroke limits are not applied (see `check_limits`). Raises
        ConvergenceError when `max_iterations` is reached (e.g. lengths no pose
        realises), SingularityError at a singular Jacobian, ValueError for a
        length that is not finite and > 0.
        """
    def forward_kinematics_info(
        self,
        lengths: ArrayLike,
        guess: Pose | None = None,
        tolerance: float = 1e-12,
        max_iterations: int = 50,
    ) -> FkSolution:
        """Like `forward_kinematics`, returning an FkSolution (pose, iterations,
        residual, pivot_ratio) instead of the pose alone.
        """
    def forward_kinematics_many(
        self,
        lengths: ArrayLike,
        guess: Pose | None = None,
        warm_start: bool = True,
        tolerance: float = 1e-12,
        max_iterations: int = 50,
    ) -> tuple[_F64, _F64, NDArray[np.bool_]]:
        """Forward kinematics of each row of `lengths` [m], shape (N, 6).

        Returns `(positions (N, 3), quaternions (N, 4) in (w, x, y, z),
        converged (N,) bool)`. Row k starts from the last converged solution
        of rows 0..k, or from `guess` while none has (`warm_start=True`, for a
        trajectory), or always from `guess` (`warm_start=False`, for unrelated
        samples); `guess` defaults to the neutral pose. A row that fails for any reason (no convergence,
        singular Jacobian, a length not finite and > 0) is NaN in both arrays
        and False in `converged`; nothing is raised for it. The GIL is released
        while solving.
        """
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]
