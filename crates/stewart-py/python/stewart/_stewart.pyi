"""Native extension of the `stewart` package; import `stewart` instead."""

import concurrent.futures
import os
from collections.abc import Callable, Iterable, Mapping
from typing import Any, Literal, TypedDict, final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import Unpack

from .reports import DesignReport, FrictionFit, SearchReport, ValveFit

__all__ = [
    "__version__",
    "StewartError",
    "ConvergenceError",
    "SingularityError",
    "LimitError",
    "Pose",
    "Geometry",
    "FkSolution",
    "SimulationError",
    "Plant",
    "State",
    "StateRate",
    "Measurement",
    "Trajectory",
    "DesiredMotion",
    "ModelBasedController",
    "PidController",
    "Command",
    "Run",
    "_Episode",
    "_design_search_part",
    "simulate",
    "simulate_many",
    "frequency_response",
    "linear_frequency_response",
    "default_options",
    "option_table",
    "design",
    "design_search",
    "identify_valve",
    "identify_valve_csv",
    "identify_friction",
    "identify_friction_csv",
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
    """A pose breaks a mechanical limit; attributes `leg` (the array index 0..5 of the leg that messages call L1..L6), `kind` ('stroke', 'base_joint' or 'platform_joint'), `value` (length [m] or angle [rad]) and `bounds` ((lower, upper), same unit)."""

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
        design angle `theta_s` [rad] (default 5°, in (0, π/3)). An unknown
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
        length that is not finite, > 0 and at most 1e6 m or for lengths no pose
        realises, StewartError when only a non-physical assembly is found.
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
        singular Jacobian, a bad or unreachable length, a non-physical assembly) is NaN in both arrays
        and False in `converged`; nothing is raised for it. `max_iterations`
        is at most 10000 here (a row that needs more does not converge). The
        GIL is released while solving, and Ctrl-C stops the batch
        (KeyboardInterrupt, checked every 20 ms).
        """
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

# --- the plant, desired motions, controllers, closed-loop runs ----------------

_Axis = Literal["surge", "sway", "heave", "roll", "pitch", "yaw"]
_Scheme = Literal["oejf", "js", "os"]
_Law = Literal["compressible", "paper", "force-loop", "observer-force-loop"]
_Saturation = Literal["qp", "clip"]
_ControllerFn = Callable[[float, _F64, _F64], ArrayLike]

class _Options(TypedDict, total=False):
    """The keywords of `simulate` (see its docstring for units and defaults)."""

    preset: Literal["davliakos2008", "bose"]
    theta_s_deg: float | None
    duration: float
    dt: float
    integrator: Literal["rk4", "bs3"]
    rtol: float
    atol: float
    control_rate: float | str
    record_rate: float
    scene_rate: float
    scenario: str | Trajectory
    axis: _Axis
    step_size: float
    step_time: float
    sine_amplitude: float
    sine_frequency: float
    scheme: _Scheme
    controller: Literal["model-based", "pid"] | ModelBasedController | PidController | _ControllerFn
    law: _Law
    plant: Literal["hydraulic", "ideal"]
    saturation: _Saturation
    mismatch: float
    dynamic_mismatch: float | None
    kinematic_mismatch: float | None
    mismatch_seed: int | None
    bulk_modulus_mismatch: float
    dead_volume_mismatch: float
    natural_frequency: float
    damping: float
    force_loop_bandwidth: float
    observer_bandwidth: float
    transient: float
    pid_kp: float | None
    pid_ki: float | None
    pid_kd: float | None
    length_resolution: float
    length_noise: float
    speed_resolution: float
    speed_noise: float
    sensor_seed: int

class _SineTestOptions(TypedDict, total=False):
    """The keywords of `frequency_response`: those of `simulate` but the ones the sine tests set."""

    preset: Literal["davliakos2008", "bose"]
    theta_s_deg: float | None
    dt: float
    integrator: Literal["rk4", "bs3"]
    rtol: float
    atol: float
    control_rate: float | str
    record_rate: float
    scene_rate: float
    step_size: float
    step_time: float
    scheme: _Scheme
    controller: Literal["model-based", "pid"]
    law: _Law
    plant: Literal["hydraulic", "ideal"]
    saturation: _Saturation
    mismatch: float
    dynamic_mismatch: float | None
    kinematic_mismatch: float | None
    mismatch_seed: int | None
    bulk_modulus_mismatch: float
    dead_volume_mismatch: float
    natural_frequency: float
    damping: float
    force_loop_bandwidth: float
    observer_bandwidth: float
    transient: float
    pid_kp: float | None
    pid_ki: float | None
    pid_kd: float | None
    length_resolution: float
    length_noise: float
    speed_resolution: float
    speed_noise: float
    sensor_seed: int

class SimulationError(StewartError):
    """A closed-loop run stopped early; attributes `time` (simulated time of the failure [s]), `reason` (what went wrong) and `kind` ('control': the controller failed, with the forward-kinematics error as `__cause__` when FK failed; 'diverged': the plant state became non-finite; 'output': a sink failed; 'step': the adaptive integrator's step fell below its minimum or was rejected too often; 'scenario': the desired motion became non-finite, its amplitude, step, frequency or file values out of range)."""

    time: float
    reason: str
    kind: Literal["control", "diverged", "output", "step", "scenario", "other"]

@final
class Plant:
    """A validated, immutable plant: a rigid platform on six hydraulic legs
    (geometry, moving body, cylinders, valves, supply, friction).

    Build one with `Plant.preset(name, theta_s=None)`. Valve commands are
    currents [A] for the servovalve of "davliakos2008" and voltages [V] for
    the proportional valve of "bose"; "commands" below means either.
    """

    @staticmethod
    def preset(name: str, theta_s: float | None = None) -> Plant:
        """A preset by name: "davliakos2008" ([D&P] with the hydraulic values of
        docs/model.md §6.6: servovalve, currents in A) or "bose" ([Bose]:
        proportional valve, commands in V) with design angle `theta_s` [rad]
        (default 5°). An unknown name, or `theta_s` given to davliakos2008,
        raises ValueError.
        """
    @property
    def geometry(self) -> Geometry:
        """The joint layout."""
    @property
    def actuation(self) -> Literal["hydraulic", "ideal"]:
        """How the legs produce force: "hydraulic" (compressible chambers fed
        by the valve's bridge) or "ideal" (the controller's incompressible
        two-orifice actuator).
        """
    def ideal(self) -> Plant:
        """The same plant driven by the ideal actuator (docs/model.md §6.4)."""
    def parameters(self) -> dict[str, Any]:
        """Every parameter by name in SI units: scalars as floats, vectors as
        numpy arrays (`inertia` (3,) the diagonal in P, `inertia_matrix`
        (3, 3), `base_joints` and `platform_joints` (6, 3),
        `neutral_position` (3,)). Valve entries follow the valve kind:
        `valve_k1`, `valve_k01`, `rated_current` for a servovalve;
        `valve_cv`, `valve_cl`, `max_command`, `dead_band` for a
        proportional valve.
        """
    def max_stable_dt(self) -> float:
        """Largest RK4 step this plant tolerates [s] (stiff chambers, friction
        at rest, end stops).
        """
    def static_leg_forces(self, pose: Pose) -> _F64:
        """Leg forces [N], shape (6,), that hold the platform still at `pose`
        (`J⁻ᵀ [0, 0, m g, 0, 0, 0]`). Raises ValueError at a singular pose.
        """
    def initial_state(
        self,
        pose: Pose | None = None,
        twist: ArrayLike | None = None,
        pressures: ArrayLike | None = None,
    ) -> State:
        """A state at `pose` (default: the neutral pose).

        `twist` (6,) `[v, ω]` in W [m/s, rad/s] defaults to rest.
        `pressures` (6, 2) cap and rod chamber pressures [Pa absolute]
        default to the hydraulic equilibrium at rest at `pose` (docs/model.md
        §6.6; its holding commands are `holding_commands(state)`), in which
        case the valve spool, if modelled, starts at the holding command.
        Raises ValueError at a pose no valve command can hold, and for a
        state outside physics, naming the field: a pose some leg cannot reach
        within its stroke, a non-finite entry, a negative absolute pressure.
        """
    def holding_commands(self, state: State) -> _F64:
        """The holding commands [A or V], shape (6,), of the hydraulic
        equilibrium at rest at the state's pose. Raises ValueError where no
        command holds the platform.
        """
    def derivative(self, state: State, commands: ArrayLike, at_rest_forces: ArrayLike | None = None) -> StateRate:
        """The rate of `state` under valve `commands` (6,) [A or V] held
        constant.

        `at_rest_forces` (6,) [N] matters only to the ideal actuator: the
        force of a closed valve at rest (the controller's command); None
        means the stall force.
        """
    def step(
        self, state: State, commands: ArrayLike, dt: float, at_rest_forces: ArrayLike | None = None
    ) -> State:
        """The state after one classical RK4 step of `dt` [s] under `commands`
        (6,) [A or V] held over the step (chamber pressures then kept at or
        above the vapour floor). `dt` must be finite, > 0 and at most
        `max_stable_dt()` (ValueError naming `dt` otherwise).
        """
    def linearize(
        self,
        state: State,
        commands: ArrayLike,
        outputs: str | list[str] | tuple[str, ...] | None = None,
        at_rest_forces: ArrayLike | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The linear model `ż = A z + B u`, `y = C z + D u` about `state` under
        valve `commands` (6,) [A or V]: a tuple of numpy arrays `(A, B, C, D)`
        by central differences of `derivative` (relative accuracy about 1e-9;
        docs/analysis.md §1).

        `z` is the state's perturbation: position [m] and rotation vector
        [rad] in W (3 + 3, not the quaternion's four), `[v, ω]` (6), the
        chamber pressures cap and rod leg by leg (12), then the spool (6),
        spool rate (6), supply pressure (1) and bristle (6) states the plant
        integrates; `linear_names` gives the names. `u` is the six commands.
        `outputs` is a sequence of blocks stacked in order: "pose" (position
        and rotation vector, 6), "twist" (6), "leg_lengths" (6),
        "leg_speeds" (6), "pressures" (12), "leg_forces" (6). Raises
        ValueError for an unknown output or a state outside physics, naming
        the field.
        """
    def linear_names(
        self, outputs: str | list[str] | tuple[str, ...] | None = None
    ) -> tuple[list[str], list[str], list[str]]:
        """The names of `linearize`'s states, inputs and outputs for these
        `outputs`: three lists of str (e.g. "x", "theta_z", "p1_3", "u1", "F6").
        """
    def natural_frequencies(self, pose: Pose | None = None) -> dict[str, Any]:
        """The undamped hydraulic natural frequencies at `pose` (default: the
        neutral pose), docs/analysis.md §2: `K = Jᵀ diag(k_i) J` with
        `k_i = β (A1²/V1 + A2²/V2)` (dead volumes included; the valve's
        flow–pressure coefficient and the leakage are not) against the mass
        matrix `M` (the legs' too when they have mass). A dict:
        "frequencies_hz" (6,) ascending, "dominant" (6 names: "surge", "sway",
        "heave", "roll", "pitch", "yaw"), "dominant_share" (6,) of each mode's
        kinetic energy, "shapes" (6, 6) one unit mode shape per row
        `[x, y, z (m), θx, θy, θz (rad)]` in W, "leg_stiffness" (6,) [N/m],
        "stiffness" and "mass" (6, 6). Raises ValueError for the ideal
        actuator (incompressible) or a pose no leg reaches.
        """
    def measure(self, state: State) -> Measurement:
        """The exact sensor readings of `state`: leg lengths and speeds by
        inverse kinematics, pose, twist and pressures as they are.
        """
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class State:
    """What changes in a simulation: pose, twist, chamber pressures (and the
    valve, supply and friction states the plant may carry). Immutable; make
    one with `Plant.initial_state`.
    """

    @property
    def pose(self) -> Pose:
        """Platform pose."""
    @property
    def twist(self) -> _F64:
        """Twist `[v, ω]` [m/s, rad/s], both in W, shape (6,)."""
    @property
    def pressures(self) -> _F64:
        """Chamber pressures `[cap, rod]` per leg [Pa absolute], shape (6, 2)."""
    @property
    def energy_in(self) -> float:
        """Hydraulic energy delivered at the valve ports since the start [J]."""

@final
class StateRate:
    """The rate of a State under given valve commands, and the intermediate
    quantities of the stages (leg speeds, flows, forces). From
    `Plant.derivative`.
    """

    @property
    def linear_acceleration(self) -> _F64:
        """`v̇` [m/s²] in W, shape (3,)."""
    @property
    def angular_acceleration(self) -> _F64:
        """`ω̇` [rad/s²] in W, shape (3,)."""
    @property
    def pressure_rates(self) -> _F64:
        """`[ṗ_cap, ṗ_rod]` per leg [Pa/s], shape (6, 2)."""
    @property
    def leg_lengths(self) -> _F64:
        """Leg lengths [m], shape (6,)."""
    @property
    def leg_speeds(self) -> _F64:
        """Leg speeds `l̇` [m/s], shape (6,)."""
    @property
    def applied_commands(self) -> _F64:
        """Valve signals applied after saturation (and spool lag) [A or V], shape (6,)."""
    @property
    def piston_forces(self) -> _F64:
        """Piston forces `A1 p1 − A2 p2` [N], shape (6,)."""
    @property
    def friction_forces(self) -> _F64:
        """Friction forces, signed like the leg speeds [N], shape (6,)."""
    @property
    def leg_forces(self) -> _F64:
        """Net axial force of each leg on the platform after friction and end
        stops [N], shape (6,).
        """
    @property
    def valve_flows(self) -> _F64:
        """`[net flow into the cap chamber, net flow out of the rod chamber]`
        per leg [m³/s], shape (6, 2).
        """
    @property
    def supply_flow(self) -> float:
        """Total flow drawn from the supply [m³/s]."""
    @property
    def hydraulic_power(self) -> float:
        """Hydraulic power `(ps − pT) Q_s` [W] ([D&P] Fig. 10d)."""

@final
class Measurement:
    """What the sensors report to a controller: leg lengths [m] and speeds
    [m/s], pose, twist, chamber pressures [Pa]. Each feedback scheme reads
    its part (OEJF and JS the legs, OS the pose and twist, the force loop
    the pressures).

    `Measurement(lengths, speeds, pose, twist=None, pressures=None)`:
    `twist` (6,) `[v, ω]` in W defaults to zero and `pressures` (6, 2) to
    zero. `Plant.measure(state)` gives the exact measurement of a state.
    """

    def __new__(
        cls,
        lengths: ArrayLike,
        speeds: ArrayLike,
        pose: Pose,
        twist: ArrayLike | None = None,
        pressures: ArrayLike | None = None,
    ) -> Measurement: ...
    @property
    def lengths(self) -> _F64:
        """Leg lengths [m], shape (6,)."""
    @property
    def speeds(self) -> _F64:
        """Leg speeds [m/s], shape (6,)."""
    @property
    def pose(self) -> Pose:
        """Platform pose."""
    @property
    def twist(self) -> _F64:
        """Twist `[v, ω]` in W, shape (6,)."""
    @property
    def pressures(self) -> _F64:
        """Chamber pressures `[cap, rod]` per leg [Pa], shape (6, 2)."""

@final
class Trajectory:
    """A desired-motion source: pose, twist and accelerations (all in W) at any
    time. Motions are offsets from a home pose (usually
    `plant.geometry.neutral`). Build one with the static methods; pass it to
    `simulate(scenario=...)` or sample it with `sample(t)`.
    """

    @staticmethod
    def paper(home: Pose) -> Trajectory:
        """[D&P] eq. 23 about `home`: x = 0.2 sin(2π f1 t), y = 0.1 cos(2π f1 t),
        z = z0 + 0.1 sin(2π f1 t) [m]; Z-Y-Z angles p = 10° cos(2π f2 t),
        q = r = 30° sin(2π f2 t); f1 = 0.6 Hz, f2 = 0.3 Hz.
        """
    @staticmethod
    def basic(home: Pose, axis: _Axis, start: float = 0.0) -> Trajectory:
        """A [Bose] §VI basic motion: from `home` to the envelope limit along
        `axis` ("surge", "sway", "heave" [m]; "roll", "pitch", "yaw" [rad]:
        0.05, 0.05, 0.15 m and 10°), with a trapezoidal speed profile
        (0.3 m/s, 3 m/s²; 20 °/s, 200 °/s²) starting at `start` [s].
        """
    @staticmethod
    def step(home: Pose, axis: _Axis, size: float, at: float) -> Trajectory:
        """A step of `size` [m or rad] along `axis` at time `at` [s]; the
        desired rates are zero. `size` is within ±1e9 (ValueError otherwise).
        """
    @staticmethod
    def sine(home: Pose, axis: _Axis, amplitude: float, frequency: float) -> Trajectory:
        """`amplitude · sin(2π frequency t)` along `axis` [m or rad, Hz]. The
        amplitude and the peak speed and acceleration are within ±1e9
        (ValueError otherwise).
        """
    @staticmethod
    def timed_poses(times: ArrayLike, positions: ArrayLike, quaternions: ArrayLike) -> Trajectory:
        """Timed poses: `times` (N,) [s] strictly increasing (N ≥ 2),
        `positions` (N, 3) [m], `quaternions` (N, 4) unit (w, x, y, z).
        Interpolated (position by cubic Hermite with Catmull–Rom tangents,
        orientation by slerp) and held at the ends. Bad samples raise
        ValueError naming the index.
        """
    @staticmethod
    def hold(pose: Pose) -> Trajectory:
        """Hold `pose` for ever."""
    def sample(self, t: float) -> DesiredMotion:
        """The desired motion at time `t` [s]; a non-finite `t` raises
        ValueError naming `t`."""

@final
class DesiredMotion:
    """Desired pose and its first two derivatives at one time."""

    @property
    def pose(self) -> Pose:
        """Desired pose."""
    @property
    def twist(self) -> _F64:
        """Desired twist `[v, ω]` [m/s, rad/s] in W, shape (6,)."""
    @property
    def linear_acceleration(self) -> _F64:
        """Desired `v̇` [m/s²] in W, shape (3,)."""
    @property
    def angular_acceleration(self) -> _F64:
        """Desired `ω̇` [rad/s²] in W, shape (3,)."""

@final
class ModelBasedController:
    """The model-based controller of [D&P] §4 in geometric form (docs/model.md §8),
    with its own copy of the plant model.

    `ModelBasedController(plant, scheme="oejf", law="observer-force-loop",
    natural_frequency=10π, damping=1.0, saturation="qp",
    force_loop_bandwidth=300.0, observer_bandwidth=20.0, mismatch=0.0,
    mismatch_seed=None, dynamic_mismatch=None, kinematic_mismatch=None,
    bulk_modulus_mismatch=0.0, dead_volume_mismatch=0.0)`:

    - `plant`: the Plant whose model the controller copies (a servovalve
      plant: "davliakos2008");
    - `scheme`: "oejf" (measured lengths → FK → pose, the paper's), "js"
      (errors in leg space) or "os" (pose and twist measured);
    - `law`: "observer-force-loop" (default), "compressible", "paper" ([D&P] eq. 20–21 as written;
      locks the hydraulic plant, docs/model.md §8.1), "force-loop" (needs the
      chamber pressures); "observer-force-loop" is the force loop on observed
      pressures, leg lengths and speeds only;
    - `natural_frequency` ω_n [rad/s] and `damping` ζ of the error dynamics
      (`Kp = ω_n²`, `Kv = 2ζω_n`);
    - `saturation`: "qp" (allocation QP) or "clip";
    - `force_loop_bandwidth` λ_F [1/s] of the force-loop law;
    - `observer_bandwidth` λ_o [1/s] of the observer's force injection
      (observer-force-loop law; 0: none);
    - `mismatch` f: the model's mass, inertia and joint vectors × (1 + f);
      with `mismatch_seed`, each joint coordinate and the mass drawn within
      ±f instead (f in [0, 1));
    - `dynamic_mismatch` (mass and inertia) and `kinematic_mismatch` (joint
      vectors): the two parts of `mismatch` apart, each None to take
      `mismatch` (not together with a nonzero `mismatch`);
    - `bulk_modulus_mismatch` f: the model's bulk modulus β × (1 + f);
      `dead_volume_mismatch` f: both chambers' dead volumes × (1 + f).

    The model errors mean what the `simulate` options of the same names
    mean, and are checked alike (finite and > -1).

    Bad values raise ValueError naming the option. The controller keeps
    state between updates (the FK warm start, the previous force command);
    `simulate(controller=c)` runs a copy of it, reset to the run's start.
    """

    def __new__(
        cls,
        plant: Plant,
        scheme: _Scheme = "oejf",
        law: _Law = "observer-force-loop",
        natural_frequency: float = 31.41592653589793,
        damping: float = 1.0,
        saturation: _Saturation = "qp",
        force_loop_bandwidth: float = 300.0,
        observer_bandwidth: float = 20.0,
        mismatch: float = 0.0,
        mismatch_seed: int | None = None,
        dynamic_mismatch: float | None = None,
        kinematic_mismatch: float | None = None,
        bulk_modulus_mismatch: float = 0.0,
        dead_volume_mismatch: float = 0.0,
    ) -> ModelBasedController: ...
    @property
    def scheme(self) -> _Scheme:
        """"oejf", "js" or "os"."""
    @property
    def law(self) -> _Law:
        """"compressible", "paper", "force-loop" or "observer-force-loop"."""
    @property
    def saturation(self) -> _Saturation:
        """"qp" or "clip"."""
    @property
    def natural_frequency(self) -> float:
        """ω_n [rad/s]."""
    @property
    def damping(self) -> float:
        """ζ."""
    @property
    def gains(self) -> tuple[float, float]:
        """`(Kp, Kv) = (ω_n², 2ζω_n)` [1/s², 1/s]."""
    @property
    def force_loop_bandwidth(self) -> float:
        """λ_F [1/s]."""
    @property
    def observer_bandwidth(self) -> float:
        """λ_o [1/s]."""
    @property
    def model_geometry(self) -> Geometry:
        """The controller's copy of the joint layout (scaled or perturbed by
        the mismatch).
        """
    @property
    def model_mass(self) -> float:
        """The controller's copy of the moving mass [kg]."""
    @property
    def model_inertia(self) -> _F64:
        """The controller's copy of the inertia about the centre of mass in P
        [kg m²], shape (3, 3).
        """
    def reset(self, pose: Pose) -> None:
        """Restart the FK warm start at `pose` and forget the previous force
        command.
        """
    def update(self, t: float, desired: DesiredMotion, measurement: Measurement) -> Command:
        """One update at time `t` [s]: the Command for the desired motion and
        the measurement. Raises ConvergenceError or SingularityError when
        forward kinematics of the measured lengths fails (OEJF), and
        SingularityError at a singular Jacobian.
        """
    def follow_forces(self, t: float, forces: ArrayLike, measurement: Measurement) -> Command:
        """The inner loop alone at time `t` [s]: the law's currents that make
        the pistons follow `forces` (6,) [N], each clipped into its leg's
        reachable band (`Command.forces` are the clipped ones, `saturated`
        says whether one was), for a caller that picks the forces (an outer
        loop of its own, a learning agent). The pose is FK of the measured
        lengths (the measured pose under OS); the force rate, the pressure
        observer and the FK warm start carry over between calls as in
        `update`. Raises as `update` does; non-finite forces raise ValueError.
        """

@final
class PidController:
    """Per-leg PID on leg-length error, the industrial baseline:
    `i = Kp e + Ki ∫e + Kd ė`, `e = l_des − l`, integrator frozen while the
    output saturates at `limit`.

    `PidController(plant, kp=None, ki=None, kd=None)`: gains [A/m,
    A/(m s), A s/m] (V for a proportional valve); None takes the default
    suited to the plant's valve (1 mA/mm and 20 mA/(mm s) on a 40 mA valve,
    no D). The output limit is the valve's rated command. Negative gains
    raise ValueError. `simulate(controller=c)` runs a copy of it in its
    present state.
    """

    def __new__(
        cls, plant: Plant, kp: float | None = None, ki: float | None = None, kd: float | None = None
    ) -> PidController: ...
    @property
    def kp(self) -> float:
        """Proportional gain [A/m]."""
    @property
    def ki(self) -> float:
        """Integral gain [A/(m s)]."""
    @property
    def kd(self) -> float:
        """Derivative gain [A s/m]."""
    @property
    def limit(self) -> float:
        """Output limit [A or V]."""
    def update(self, t: float, desired: DesiredMotion, measurement: Measurement) -> Command:
        """One update at time `t` [s]: the Command (currents only; forces are
        NaN) for the desired motion and the measured leg lengths and speeds.
        """

@final
class Command:
    """A controller's output for one update."""

    @property
    def currents(self) -> _F64:
        """Valve commands [A or V], shape (6,)."""
    @property
    def forces(self) -> _F64:
        """Commanded piston forces after saturation [N], shape (6,) (NaN for
        controllers that command no force).
        """
    @property
    def saturated(self) -> bool:
        """Some leg's demand was beyond the valve's reach."""
    @property
    def pose(self) -> Pose:
        """The pose the law used (the FK result for OEJF)."""

@final
class Run:
    """A finished closed-loop run: its samples at the record rate as numpy
    arrays (each access makes a new array; N samples, the last at the end of
    the run), its summary, and its MCAP export.
    """

    @property
    def time(self) -> _F64:
        """Sample times [s], shape (N,)."""
    @property
    def position(self) -> _F64:
        """Centre-of-mass position in W [m], shape (N, 3)."""
    @property
    def desired_position(self) -> _F64:
        """Desired position in W [m], shape (N, 3)."""
    @property
    def position_error(self) -> _F64:
        """`p_des − p` [m], shape (N, 3)."""
    @property
    def quaternion(self) -> _F64:
        """Orientation as unit quaternions (w, x, y, z), shape (N, 4)."""
    @property
    def desired_quaternion(self) -> _F64:
        """Desired orientation (w, x, y, z), shape (N, 4)."""
    @property
    def orientation_error(self) -> _F64:
        """Orientation error `log(R_des Rᵀ)^∨` as a rotation vector in W [rad],
        shape (N, 3).
        """
    @property
    def estimated_position_error(self) -> _F64:
        """The position error as the controller sees it: `p_des` less the pose
        its law used (OEJF: forward kinematics through its own model's joint
        vectors; OS and the PID: the measured pose; JS works in leg space on
        the desired pose, so zero) [m], shape (N, 3). Under OEJF and OS equal
        to `position_error`, to FK's tolerance, without a kinematic model
        error.
        """
    @property
    def estimated_orientation_error(self) -> _F64:
        """The orientation error as the controller sees it, a rotation vector in
        W [rad], shape (N, 3).
        """
    @property
    def leg_lengths(self) -> _F64:
        """Leg lengths [m], shape (N, 6)."""
    @property
    def leg_speeds(self) -> _F64:
        """Leg speeds [m/s], shape (N, 6)."""
    @property
    def currents(self) -> _F64:
        """Valve commands applied [A] (V for bose), shape (N, 6)."""
    @property
    def leg_forces(self) -> _F64:
        """Net axial leg forces on the platform after friction [N], shape (N, 6)."""
    @property
    def pressures(self) -> _F64:
        """Chamber pressures `[cap, rod]` per leg [Pa absolute], shape (N, 6, 2)."""
    @property
    def valve_flows(self) -> _F64:
        """`[net flow into the cap chamber, net flow out of the rod chamber]`
        per leg [m³/s], shape (N, 6, 2).
        """
    @property
    def supply_flow(self) -> _F64:
        """Flow drawn from the supply [m³/s], shape (N,)."""
    @property
    def power(self) -> _F64:
        """Hydraulic power `(ps − pT) Q_s` [W], shape (N,)."""
    @property
    def saturated(self) -> NDArray[np.bool_]:
        """Whether the controller saturated at the last update, shape (N,) bool."""
    @property
    def final_state(self) -> State:
        """The plant state at the end of the run."""
    @property
    def duration(self) -> float:
        """Simulated time [s]."""
    @property
    def wall_time(self) -> float:
        """Wall time of the loop [s]."""
    def summary(self) -> dict[str, Any]:
        """The run's metrics as a dict with the keys of `stewart simulate
        --json` (errors in m and rad, `settling_time_s` None when the errors
        never settle, peaks, energy, timing).
        """
    def options(self) -> dict[str, Any]:
        """The options of the run, every key of `default_options()` (a Python
        controller or Trajectory shows as its configured default, and
        scenario "python").
        """
    def to_pandas(self) -> Any:
        """The samples as a pandas DataFrame, one row per sample, indexed by
        `time_s`, one flat column per series with its unit in the name:
        `position_x_m` … `position_z_m`, `desired_position_*_m`,
        `position_error_*_m`, `quaternion_w` … `quaternion_z`,
        `desired_quaternion_*`, `orientation_error_*_rad`,
        `estimated_position_error_*_m`, `estimated_orientation_error_*_rad`
        (the errors as the controller sees them), per leg 1–6
        `leg_length_1_m`, `leg_speed_1_m_s`, `command_1_A` (`_V` for bose),
        `leg_force_1_N`, `cap_pressure_1_Pa`, `rod_pressure_1_Pa`,
        `cap_valve_flow_1_m3_s`, `rod_valve_flow_1_m3_s`, and
        `supply_flow_m3_s`, `power_W`, `saturated`. Needs pandas (`pip
        install 'stewart[pandas]'`; ImportError saying so otherwise).
        """

    def to_xarray(self) -> Any:
        """The samples as an xarray Dataset with dimensions `time` [s], `axis`
        (x, y, z), `component` (w, x, y, z), `leg` (1–6) and `chamber` (cap,
        rod): `position`, `desired_position`, `position_error`,
        `orientation_error`, `estimated_position_error`,
        `estimated_orientation_error` (time, axis); `quaternion`, `desired_quaternion`
        (time, component); `leg_length`, `leg_speed`, `command`,
        `leg_force` (time, leg); `pressure`, `valve_flow` (time, leg,
        chamber); `supply_flow`, `power`, `saturated` (time). Each variable
        has its `units` and `long_name` attributes; the Dataset's `options`
        and `summary` attributes are the JSON text of `options()` and
        `summary()`. Needs xarray (`pip install 'stewart[xarray]'`;
        ImportError saying so otherwise).
        """

    def write_mcap(self, path: str | os.PathLike[str], overwrite: bool = False) -> None:
        """Write the run as an MCAP file for Foxglove, as `stewart simulate`
        does (protobuf, through the Foxglove SDK): `/tf`
        (foxglove.FrameTransforms) and `/state` (state.State)
        at the record rate, `/scene` (foxglove.SceneUpdate) at the scene
        rate, and the metadata records `parameters` (every option and plant
        parameter) and `summary`. Written to `<path>.partial` and renamed
        when complete; the GIL is released. A file already at `path` is kept
        and FileExistsError raised, unless `overwrite` is true; then only a
        regular file is replaced: a directory (IsADirectoryError), a device, a
        named pipe, a symbolic link to one, or the run's `csv:` scenario file
        raises OSError before anything is written. Raises OSError if the file
        cannot be written,
        and KeyboardInterrupt on Ctrl-C (checked every 20 ms of wall time);
        then `path` keeps what it held and no partial file is left.
        """
    def __len__(self) -> int: ...

class _LiveOptions(TypedDict, total=False):
    """The keys of `simulate`'s `live` dict (see its docstring for defaults)."""

    port: int
    host: str
    speed: float
    wait_for_client: bool

def simulate(
    *,
    max_record_bytes: int = 4294967296,
    live: bool | int | _LiveOptions | None = None,
    **options: Unpack[_Options],
) -> Run:
    """Run a closed loop, configured like `stewart simulate`, and return a Run.

    Every keyword is optional; `simulate()` is the paper's reference run
    ([D&P] §5: davliakos2008, OEJF scheme, observer-force-loop law, hydraulic plant,
    10 s of eq. 23 from rest at the neutral pose). The keywords are the
    flags of `stewart simulate` with underscores and the keys of its TOML
    file: one table for all three (`option_table("simulate")`;
    `default_options()` gives the defaults):

    - `preset` (str, default 'davliakos2008'): platform preset:
      davliakos2008 or bose;
    - `theta_s_deg` (float or None [deg], default None): [Bose] design angle
      θs of the bose preset; 5° when not given;
    - `duration` (float [s], default 10.0): simulated time;
    - `dt` (float [s], default 0.0001): RK4 step, at most the plant's
      stability bound (for bs3 only the grid of control ticks and records);
    - `integrator` (str, default 'rk4'): integrator: fixed-step RK4, or the
      error-controlled Bogacki–Shampine 3(2) pair: rk4, bs3;
    - `rtol` (float, default 1e-05): relative tolerance of bs3;
    - `atol` (float, default 1e-07): absolute tolerance of bs3, per nominal
      magnitude (1 m, 1 m/s, 1 rad/s, the supply pressure);
    - `control_rate` (float or str [Hz], default '1000'): controller rate
      with zero-order hold, or "continuous" (the law at every RK4 stage);
    - `record_rate` (float [Hz], default 500.0): state and transform samples
      per second;
    - `scene_rate` (float [Hz], default 50.0): 3D scene messages per second
      in the MCAP file;
    - `scenario` (str, default 'paper'): desired motion: paper, surge, sway,
      heave, roll, pitch, yaw, step, sine or csv:PATH;
    - `axis` (str, default 'heave'): axis of the step and sine scenarios:
      surge, sway, heave, roll, pitch or yaw;
    - `step_size` (float [m or rad], default 0.05): step size (m for surge,
      sway, heave; rad for roll, pitch, yaw);
    - `step_time` (float [s], default 0.5): time of the step;
    - `sine_amplitude` (float [m or rad], default 0.05): sine amplitude (m
      for surge, sway, heave; rad for roll, pitch, yaw);
    - `sine_frequency` (float [Hz], default 0.5): sine frequency;
    - `scheme` (str, default 'oejf'): feedback scheme of the model-based
      controller: oejf, js, os;
    - `controller` (str, default 'model-based'): controller: model-based,
      pid;
    - `law` (str, default 'observer-force-loop'): current law of the model-based
      controller: compressible, paper, force-loop, observer-force-loop;
    - `plant` (str, default 'hydraulic'): plant: the hydraulic model or the
      controller's ideal actuator: hydraulic, ideal;
    - `saturation` (str, default 'qp'): saturation handling: allocation QP
      or per-leg clipping: qp, clip;
    - `mismatch` (float, default 0.0): model mismatch fraction f of the
      controller's copy, dynamic and kinematic together (docs/model.md §8);
    - `dynamic_mismatch` (float or None, default None): mass and inertia
      mismatch fraction of the controller's copy; not together with a
      nonzero mismatch;
    - `kinematic_mismatch` (float or None, default None): joint-vector
      mismatch fraction of the controller's copy; not together with a
      nonzero mismatch;
    - `mismatch_seed` (int or None, default None): draw the dynamic and
      kinematic mismatch at random within ±f with this seed; f for every
      parameter when not given;
    - `bulk_modulus_mismatch` (float, default 0.0): bulk modulus mismatch
      fraction of the controller's copy (its β × (1 + f));
    - `dead_volume_mismatch` (float, default 0.0): dead volume mismatch
      fraction of the controller's copy (both chambers × (1 + f));
    - `natural_frequency` (float [rad/s], default 31.41592653589793):
      natural frequency ω_n of the error dynamics;
    - `damping` (float, default 1.0): damping ratio ζ of the error dynamics;
    - `force_loop_bandwidth` (float [1/s], default 300.0): force-loop
      bandwidth λ_F of the force-loop law;
    - `observer_bandwidth` (float [1/s], default 20.0): bandwidth λ_o of
      the pressure observer's force injection (observer-force-loop law; 0:
      none);
    - `transient` (float [s], default 1.0): start of the after-transient
      window of the metrics;
    - `pid_kp` (float or None [A/m], default None): PID proportional gain;
      the plant's default when not given;
    - `pid_ki` (float or None [A/(m s)], default None): PID integral gain;
      the plant's default when not given;
    - `pid_kd` (float or None [A s/m], default None): PID derivative gain;
      the plant's default when not given;
    - `length_resolution` (float [m], default 0.0): leg-length sensor
      resolution (0: exact);
    - `length_noise` (float [m], default 0.0): leg-length sensor noise σ;
    - `speed_resolution` (float [m/s], default 0.0): leg-speed sensor
      resolution (0: exact);
    - `speed_noise` (float [m/s], default 0.0): leg-speed sensor noise σ;
    - `sensor_seed` (int, default 0): seed of the sensor noise;

    Python objects may stand for two of them: `scenario` may be a
    stewart.Trajectory, and `controller` a ModelBasedController or
    PidController (a copy runs) or a callable `fn(t, lengths, speeds) ->
    commands`: `t` [s] and the measured leg lengths [m] and speeds [m/s] as
    (6,) float arrays in, six valve commands [A] (V for bose) out, called at
    `control_rate`. An exception it raises stops the run and propagates; a
    return value that is not six finite numbers raises ValueError. Each call
    costs a few µs on top of the function's own work (README, "Python").
    Beside a controller object, the options that configure the run's own
    controller (scheme, law, gains, saturation, bandwidths, model errors,
    PID gains) raise ValueError: the object carries its own.

    `live` also serves the run over the Foxglove WebSocket protocol while
    it is computed (Foxglove: Open connection), as `stewart simulate --live`
    does: None or False (no server), True (the defaults), a port (int), or
    a dict of these keys (`option_table("live")`):

    - `port` (int, default 8765): port of the live server (0: any free port,
      printed on stderr);
    - `host` (str, default '127.0.0.1'): address the live server binds to;
    - `speed` (float, default 1.0): live pacing: simulated seconds per
      wall-clock second (0: as fast as possible);
    - `wait_for_client` (bool, default False): hold the run until a client
      has subscribed to /tf;

    The address is written to sys.stderr. The server stops when the run
    ends, however it ends (the clients see the channels close); a port in
    use raises OSError.

    The run releases the GIL and stops with KeyboardInterrupt on Ctrl-C
    (checked every 20 ms of wall time, whatever `dt` and `record_rate`). A
    Run keeps every sample, 624 B each: `max_record_bytes` (int, default
    2**32, 4 GiB) bounds them, and a run whose samples would need more
    raises ValueError before it starts, with the estimate. So do more than
    1e10 RK4 steps (`duration / dt`), a `duration` that is not a whole
    number of steps `dt`, and a `record_rate` above 1/dt. An unknown keyword
    or a bad value raises ValueError naming it (TypeError for a wrong type);
    a run that stops early raises SimulationError (`time`, `reason`,
    `kind`).
    """

def frequency_response(
    axis: _Axis,
    frequencies: ArrayLike,
    amplitude: float,
    *,
    settle: float = 1.0,
    periods: int = 4,
    threads: int | None = None,
    **options: Unpack[_SineTestOptions],
) -> tuple[_F64, _F64]:
    """The frequency response of one axis by sine tests (in parallel Rust
    threads, the GIL released): `(gain, phase)`, arrays of shape (N,) for
    the N `frequencies` [Hz].

    Each test is the sine scenario along `axis` ("surge", "sway", "heave",
    "roll", "pitch" or "yaw") with `amplitude` [m or rad] at one frequency,
    run for `settle` [s] and then `periods` whole periods. Over the whole
    periods at the end of the record after the settle time, the actual and
    the desired motion along the axis (the displacement from the neutral
    pose, or the component of the rotation vector `log(R R_home^T)`) are
    each fitted by least squares with `c + a sin ωt + b cos ωt`; `gain` is
    the ratio of the fitted amplitudes, `phase` [rad] the actual's phase
    less the desired's (negative: a lag), unwrapped along `frequencies` in
    the order given. The record rate is raised to 20 samples per period
    where needed.

    `options` are the keywords of `simulate` (its run table) but `axis`,
    `scenario`, `duration`, `sine_amplitude` and `sine_frequency`, which the
    tests set. `threads` (int ≥ 1, None: the number of CPUs) bounds the
    threads. A bad option raises ValueError or TypeError, a test that stops
    early SimulationError, Ctrl-C KeyboardInterrupt.
    """

def linear_frequency_response(
    axis: _Axis,
    frequencies: ArrayLike,
    **options: Unpack[_SineTestOptions],
) -> tuple[_F64, _F64]:
    """The closed loop linearised about its rest at neutral, along one axis:
    `(gain, phase)` of its prediction `H(e^{jωT})`, arrays of shape (N,) for
    the N `frequencies` [Hz], the phase unwrapped in the order given.

    The map over one control period `T`, `x_{k+1} = Φ x_k + Γ r_k`, is taken
    by central differences of the real period (the model-based controller's
    update and the RK4 steps), `x` the plant's state and the controller's
    memory, `r` the desired offset, speed and acceleration along `axis`
    ("surge", "sway", "heave", "roll", "pitch" or "yaw"); see
    docs/analysis.md, "The linearised closed loop", for the layout and where
    it agrees with `frequency_response`. `options` are those of
    `frequency_response` (the model-based controller only, at a rate in Hz).
    A bad option raises ValueError or TypeError; so does a loop with no
    steady response to predict (one that does not come to rest at neutral,
    or is unstable about its rest: the compressible and paper laws at the
    defaults).
    """

def simulate_many(
    runs: Iterable[Mapping[str, Any]],
    executor: concurrent.futures.Executor | None = None,
    threads: int | None = None,
    progress: bool = False,
    max_record_bytes: int = 4294967296,
) -> list[Run | BaseException]:
    """Run many closed loops: in parallel Rust threads with the GIL released,
    or on the workers of an executor.

    `runs` is a sequence of option dicts, each taking the keywords of
    `simulate`. Returns a list in the order of `runs`: a Run for each run that
    finished, and in place of each one that did not, the exception instance
    `simulate` would have raised (ValueError, TypeError, SimulationError,
    or the exception of a Python controller) — nothing is raised for it, so
    one failure loses no other result. Test with `isinstance(r,
    BaseException)`.

    With `executor=None`, the runs go to Rust threads in this process:
    `threads` (int ≥ 1, None: the number of CPUs) bounds them; Ctrl-C stops
    every run and raises KeyboardInterrupt; Python controllers work but
    share the GIL, so they run one at a time; `max_record_bytes` bounds the
    samples of all runs together, as in `simulate`: beyond it ValueError is
    raised before any run starts.

    With `executor` any `concurrent.futures.Executor` (a
    `ProcessPoolExecutor`, Dask's `Client.get_executor()`, or anything with
    its `submit`), each run is sent as its option dict (Python objects in it
    are pickled: a Trajectory or controller object, or a module-level
    function) and built and run by `simulate` on a worker, which must import
    this `stewart` package; the Runs come back pickled, bit-identical to the
    same runs in threads. `threads` must then be None, and
    `max_record_bytes` bounds each run on its own. Ctrl-C cancels the runs
    that have not started and raises KeyboardInterrupt (started ones finish
    on their workers, unwaited).

    `progress=True` shows the runs done on stderr: a tqdm bar when tqdm is
    installed, a plain line otherwise.
    """

def default_options() -> dict[str, Any]:
    """The default of every `simulate` option, by name (the paper's run)."""

def option_table(function: str) -> list[dict[str, Any]]:
    """The option table of a function: "simulate" (its keywords, the TOML keys
    and the flags of `stewart simulate`), "design", "design_search" (its
    scalar keywords and the flags of `stewart design --search`), "identify_valve" or
    "identify_friction" (their keywords and the flags of the commands; the
    `_csv` forms take the same), or "live" (the keys of `simulate`'s `live`
    dict and the flags that go with `stewart simulate --live`). Each row
    is a dict with `name`,
    `type` ("float", "int", "str", "bool", "float or str", or the list of the
    names it takes), `optional` (None allowed), `unit`, `default` (as typed
    on the command line; "none" for None), `doc` and `help` (the line of
    `--help`).
    """

_Criterion = Literal["least-pump-flow", "least-stroke", "least-force", "largest-joint-margin"]

class _DesignOptions(TypedDict, total=False):
    """The keywords of `design` (see its docstring for units and defaults)."""

    preset: Literal["bose", "davliakos2008"]
    theta_s_deg: float | None
    dt: float
    pump_flow_lpm: float
    cylinder_rated_pressure_bar: float
    massless_legs: bool
    one_direction: bool
    control_bandwidth_hz: float | None
    frequency_ratio: float

class _SearchOptions(TypedDict, total=False):
    """The scalar keywords of `design_search` (see its docstring for units and defaults)."""

    criterion: _Criterion
    search_joint_radii: bool
    search_dt: float | None
    dead_length: float | None
    leg_diameter: float | None

class _ValveFitOptions(TypedDict, total=False):
    """The keywords of `identify_valve` and `identify_valve_csv`."""

    dead_band: float
    max_command: float
    leakage_fraction: float | None
    flow_coefficient_min: float
    flow_coefficient_max: float

class _FrictionFitOptions(TypedDict, total=False):
    """The keywords of `identify_friction` and `identify_friction_csv`."""

    regularisation_speed: float
    stribeck_speed: float | None
    stribeck_speed_min: float
    stribeck_speed_max: float

def design(**options: Unpack[_DesignOptions]) -> DesignReport:
    """The sizing report of a platform after [Bose], as `stewart design --json`
    gives it, with the time series of every analysed motion as numpy arrays.

    The keywords are the flags of `stewart design` with underscores, one
    table for both (`option_table("design")`):

    - `preset` (str, default 'bose'): platform preset: bose, davliakos2008;
    - `theta_s_deg` (float or None [deg], default None): [Bose] design angle
      θs of the bose preset; 5° when not given;
    - `dt` (float [s], default 0.001): sample step of the basic motions, at
      most 0.1 s;
    - `pump_flow_lpm` (float [L/min], default 100.0): rated flow of the pump
      for the adequacy check;
    - `cylinder_rated_pressure_bar` (float [bar], default 160.0): rated
      pressure of the cylinders for the adequacy check;
    - `massless_legs` (bool, default False): treat the legs as massless
      (davliakos2008 legs always are);
    - `one_direction` (bool, default False): analyse each basic motion
      towards +limit only, as [Bose] §VI describes;
    - `control_bandwidth_hz` (float or None [Hz], default None): closed-loop
      bandwidth the platform is to allow: checks the lowest hydraulic natural
      frequency against frequency_ratio times it; no check when not given;
    - `frequency_ratio` (float, default 3.0): least ratio of the lowest
      hydraulic natural frequency to the control bandwidth;

    The six basic motions run from neutral with trapezoidal speed profiles
    through inverse kinematics, inverse dynamics with leg inertia and
    friction, and the steady valve equations. The result, a
    `stewart.reports.DesignReport` (a dict whose keys are also typed
    attributes), has the keys of the CLI's JSON, SI unless a key names its
    unit:

    - `motions`: "surge", "sway", "heave", "roll", "pitch", "yaw" and
      "overall", each a dict of peaks: `stroke_m`, `max_joint_angle_rad`,
      `peak_leg_force_n`, `peak_leg_forces_n` (one per leg),
      `peak_piston_force_n`, `peak_pressure_pa`, `min_pressure_pa`,
      `peak_valve_command_v` (`_a` for a servovalve),
      `peak_supply_flow_m3s` and `_lpm` (valve leakage included),
      `peak_displaced_flow_m3s` and `_lpm` (no leakage: [Bose]'s pump
      flow), `peak_hydraulic_power_w`, `all_reachable`, and more;
    - `overall`: the "overall" entry again;
    - `checks`: the adequacy checks of the chosen set, dicts with `name`,
      `unit` (SI), `required`, `available`, `upper_limit`, `margin`,
      `relative_margin` and `ok`; `adequate`: every check passes;
    - `preset`, `theta_s_deg` (bose), `command_unit` ("V" or "A"),
      `supply_pressure_pa`, `supply_pressure_bar`, `tank_pressure_pa`;
    - bose only: `bose_comparison` (the heave pump flow against [Bose]'s
      49.91 L/min) and `theta_sweep` (the layout at each θs from 2° to 28°,
      dicts as in `design_search`);
    - `natural_frequencies`: the undamped hydraulic natural frequencies
      (`Plant.natural_frequencies` with the report's legs): `neutral_hz` (6,
      ascending) and `neutral_dominant`, the lowest over the sampled poses of
      the runs `lowest_hz` with `lowest_dominant`, `lowest_motion` and
      `lowest_time_s`, `frequency_ratio`, `control_bandwidth_hz` (None when not
      given) and `max_control_bandwidth_hz` (`lowest_hz / frequency_ratio`);
      with a bandwidth, `checks` holds the check against it;
    - `assumptions`: every assumption behind the numbers, as text;
    - `runs` (not in the CLI's JSON): the analysed runs by name ("surge+",
      "surge-", …, "yaw-"; only the "+" runs with `one_direction`), each a
      dict with `axis` (str), `direction` (1.0 or -1.0) and numpy arrays
      over its N samples: `time` (N,) [s]; the desired pose `position`
      (N, 3) [m] and `orientation_wxyz` (N, 4); per leg, shape (N, 6):
      `lengths`, `piston_positions` [m], `base_joint_angles`,
      `platform_joint_angles` [rad], `leg_speeds` [m/s],
      `leg_accelerations` [m/s²], `leg_forces` (axial, on the platform),
      `friction_forces`, `piston_forces`, `transverse_forces`,
      `platform_joint_forces`, `base_joint_forces` [N], `cap_pressures`,
      `rod_pressures` [Pa absolute], `commands` [V or A], `reachable`
      (bool), `cap_flows`, `rod_flows`, `valve_supply_flows`,
      `valve_tank_flows` [m³/s]; shape (N,): `supply_flow`,
      `displaced_flow` [m³/s], `supply_pressure` [Pa], `hydraulic_power`
      [W]. The keys are the fields of the Rust `InverseSample`.

    A bad value raises ValueError naming the argument, as does a `dt` that
    gives the runs more than 250000 samples in all (finer than about 23 µs
    for the bose envelope; the report keeps every sample, about 1 kB each).
    The GIL is released while the report is computed, and Ctrl-C stops it
    (KeyboardInterrupt, checked every 20 ms).
    """

def design_search(
    theta_s_deg: float | None = None,
    *,
    massless_legs: bool = False,
    theta_s_values_deg: ArrayLike | None = None,
    height: ArrayLike | None = None,
    stroke: ArrayLike | None = None,
    base_radius: ArrayLike | None = None,
    platform_radius: ArrayLike | None = None,
    executor: concurrent.futures.Executor | None = None,
    progress: bool = False,
    **options: Unpack[_SearchOptions],
) -> SearchReport:
    """Search the layout of the bose platform (θs, disc height, stroke, joint
    circles) and pick a design, as `stewart design --search` does.

    `design_search(theta_s_deg=None, *, massless_legs=False,
    theta_s_values_deg=None, height=None, stroke=None, base_radius=None,
    platform_radius=None, executor=None, progress=False, **options)`:

    - `theta_s_deg` [deg]: the bose layout the grid varies (None: the
      preset's θs, as in `design`); its body, cylinder areas, valve, supply
      and friction are kept;
    - `massless_legs`: drop the bose leg inertia estimate (both as in `design`);
    - `theta_s_values_deg` [deg], `height` [m] (disc above the base at neutral),
      `stroke` [m], `base_radius` [m], `platform_radius` [m]: the values
      each axis of the grid takes, 1-D sequences (None: θs 2°–28° every 2°,
      height 0.7–1.1 m every 0.1 m, stroke 0.25–0.45 m every 0.05 m, the
      joint circles of the layout, 0.5 m and 0.3 m, or those of
      `search_joint_radii`); arrays are not a kind of the option tables, so
      these axes are keywords of their own.

    The other keywords are the flags of `stewart design --search` with
    underscores, one table for both (`option_table("design_search")`):

    - `criterion` (str, default 'least-pump-flow'): how the design is picked
      among the feasible candidates: least-pump-flow, least-stroke,
      least-force, largest-joint-margin;
    - `search_joint_radii` (bool, default False): also vary the joint
      circles: base 0.40/0.50/0.60 m, disc 0.25/0.30/0.35 m (9x the candidates);
    - `search_dt` (float or None [s], default None): sample step of the
      basic motions in the search; the core's default when not given;
    - `dead_length` (float or None [m], default None): retracted length a
      cylinder needs beyond its stroke; the core's default when not given;
    - `leg_diameter` (float or None [m], default None): legs whose axes come
      closer than this collide; the core's default when not given;

    The core's defaults are the values `stewart design --search` prints in
    its constraints line. A candidate is feasible when it stays within the
    stroke ends and the
    joint limits on both directions of every basic motion, meets the
    retracted length (`l_min ≥ stroke + dead_length`), keeps its legs
    `leg_diameter` apart and needs piston
    forces inside the stall band of the supply. Returns a dict:
    `criterion` (str); `candidates`, every layout evaluated in grid order
    (θs outermost, then height, stroke, base and platform radius), each a
    dict with `theta_s_deg`, `height_m`, `stroke_m`, `base_radius_m`,
    `platform_radius_m`, `feasible`, `violations` (list of str),
    `stroke_used_m`, `min_clearance_m`, `retracted_length_m`,
    `max_base_joint_angle_rad`, `max_platform_joint_angle_rad`,
    `peak_displaced_flow_m3s`, `peak_displaced_flow_lpm`,
    `peak_piston_force_n` and `min_leg_distance_m`; `feasible` (int, how
    many are); `best_index` (int, or None when none is feasible) and `best`
    (that candidate, or None); `pareto_by_theta_s`, the best feasible
    candidate at each θs. `best` and `pareto_by_theta_s` are the `search`
    entry of `stewart design --search --json`. The dict is a
    `stewart.reports.SearchReport` (its keys are also typed attributes).

    `executor` (a `concurrent.futures.Executor`, as in `simulate_many`)
    spreads the search over its workers, one part per θs value, and joins
    the parts in grid order: the result is the same as without, bit for
    bit; a part that fails raises its exception here, and Ctrl-C cancels
    the parts that have not started. `progress=True` shows the parts done
    on stderr.

    A bad value raises ValueError naming the argument. The GIL is released
    while the search runs, and Ctrl-C stops it (KeyboardInterrupt, checked
    every 20 ms).
    """

def identify_valve(
    pressure_drop: ArrayLike, command: ArrayLike, flow: ArrayLike, **options: Unpack[_ValveFitOptions]
) -> ValveFit:
    """Identify a proportional valve's flow coefficient `c_v` and leakage
    coefficient `c_l` from catalogue points ([Bose] eq. 17, constrained
    least squares), as `stewart identify valve` does.

    `identify_valve(pressure_drop, command, flow, **options)`:
    `pressure_drop` [Pa], `command` [V], `flow` [m³/s] are 1-D arrays of
    equal length N, SI (from a catalogue in bar and L/min, multiply by 1e5
    and by 1e-3/60); `pressure_drop` is the total drop across the two
    metered ports (> 0), `command`'s magnitude is used, `flow` ≥ 0. The
    keywords are the flags of `stewart identify valve` with underscores
    (`option_table("identify_valve")`):

    - `dead_band` (float [V], default 0.5): dead band e0 of the valve;
    - `max_command` (float [V], default 10.0): rated command e_max of the
      valve;
    - `leakage_fraction` (float or None, default None): tie c_l to c_v by
      this leakage fraction of rated flow, in [0, 1), as [Bose] does; c_l is
      fitted when not given;
    - `flow_coefficient_min` (float [m³/(s V √Pa)], default 0.0): lower
      bound on the flow coefficient c_v, at most 1e-2 (a thousand times the
      largest valves);
    - `flow_coefficient_max` (float [m³/(s V √Pa)], default inf): upper
      bound on the flow coefficient c_v;

    The model is `Q = (c_v (|e| − e0)⁺ + 2 c_l) √(Δp / 2)` with `c_v ≥ 0`,
    `c_l ≥ 0`. Returns a `stewart.reports.ValveFit` (a dict) with the keys
    of `stewart identify valve --json` (less `file`): `flow_coefficient_si` [m³/(s V √Pa)] and
    `leakage_coefficient_si` [m³/(s √Pa)], their standard errors
    `flow_coefficient_std_si` and `leakage_coefficient_std_si` (None when
    unknown: a coefficient on its bound, or no more points than parameters;
    with `leakage_fraction`, `c_l = κ c_v` and its error is κ times that of
    c_v), the same in catalogue units `c_v_lpm_per_v_sqrt_bar`,
    `c_l_lpm_per_sqrt_bar`, `c_v_std_lpm_per_v_sqrt_bar`,
    `c_l_std_lpm_per_sqrt_bar`, `leakage_fraction` (implied),
    `leakage_model` ("free" or "fraction"), `dead_band_v`,
    `max_command_v`, `points` (N), `residual_rms_m3s`, `residual_rms_lpm`,
    `residual_max_lpm`; and, not in the CLI's JSON, `residual_max_m3s`,
    `predicted_m3s` (N,) (the model's flow at each point) and
    `residuals_m3s` (N,) (`flow` − predicted).

    A bad value raises ValueError naming it, as do too few points (2, or 1
    with `leakage_fraction`) and data that cannot determine the
    coefficients (fewer than two distinct openings `(|e| − e0)⁺`, nearly
    proportional regressors, results that overflow); the residuals are
    those of the returned coefficients; a solver that fails raises
    StewartError. Ctrl-C stops the fit (KeyboardInterrupt).
    """

def identify_valve_csv(path: str | os.PathLike[str], **options: Unpack[_ValveFitOptions]) -> ValveFit:
    """`identify_valve` on a CSV file of catalogue points, as `stewart
    identify valve FILE.csv` reads it.

    `identify_valve_csv(path, **options)`, with the keywords of
    `identify_valve`: the columns, in any order (a line starting with '#' is a comment), are
    `pressure_drop_bar` (or `pressure_drop_pa`), `command_v` and `flow_lpm`
    (or `flow_m3s`). Returns the dict of `identify_valve` with `file` (the
    path as given) and the data read, in SI: `pressure_drop_pa`,
    `command_v` and `flow_m3s`, each (N,).

    A file that cannot be read raises OSError (e.g. FileNotFoundError); a
    malformed one ValueError with `file:line:column: what`; bad data or
    options ValueError naming the file and the value.
    """

def identify_friction(speed: ArrayLike, force: ArrayLike, **options: Unpack[_FrictionFitOptions]) -> FrictionFit:
    """Identify the friction curve of a leg from (speed, force) samples
    (docs/model.md §7, constrained least squares per side of motion), as
    `stewart identify friction` does.

    `identify_friction(speed, force, **options)`: `speed` [m/s] and
    `force` [N] are 1-D arrays of equal length N, the leg speed and the
    friction force, signed like the speed (samples at zero speed are
    skipped; each side needs at least three). The keywords are the flags of
    `stewart identify friction` with underscores
    (`option_table("identify_friction")`):

    - `regularisation_speed` (float [m/s], default 0.001): regularisation
      speed v_ε of the tanh (given, not fitted);
    - `stribeck_speed` (float or None [m/s], default None): the Stribeck
      speed v_s; searched between the two bounds below when not given;
    - `stribeck_speed_min` (float [m/s], default 0.0001): lower end of the
      Stribeck speed search;
    - `stribeck_speed_max` (float [m/s], default 1.0): upper end of the
      Stribeck speed search;

    The model per side is `F = b v + (Fc + (Fs − Fc) exp(−(v/v_s)²))
    tanh(v/v_ε)` with `b ≥ 0`, `Fc ≥ 0`, `Fs ≥ Fc`, one v_s for both sides.
    Returns a `stewart.reports.FrictionFit` (a dict) with the keys of
    `stewart identify friction --json` (less `file`): `extension` and `retraction`, each a dict with
    `viscous_n_s_m` (b), `coulomb_n` (Fc), `static_n` (Fs, the breakaway
    force), their standard errors `viscous_std`, `coulomb_std`,
    `static_std`, and `samples` (used on that side);
    `stribeck_speed_m_s`, `regularisation_speed_m_s`, `samples` (N),
    `residual_rms_n`, `residual_max_n`; and, not in the CLI's JSON,
    `predicted_n` (N,) (the model's force at each sample) and `residuals_n`
    (N,) (`force` − predicted).

    A bad value raises ValueError naming it, as do data that cannot
    determine the curve: fewer than 3 samples or 3 distinct speeds on a
    side, fewer than 7 distinct speeds in all when v_s is searched, nearly
    proportional regressors at the chosen v_s, results that overflow. A
    standard error is None when unknown (a parameter on its bound); the
    residuals are those of the returned curve. A solver that fails raises
    StewartError; Ctrl-C stops the fit (KeyboardInterrupt).
    """

def identify_friction_csv(
    path: str | os.PathLike[str], **options: Unpack[_FrictionFitOptions]
) -> FrictionFit:
    """`identify_friction` on a CSV file of samples, as `stewart identify
    friction FILE.csv` reads it.

    `identify_friction_csv(path, **options)`, with the keywords of
    `identify_friction`: the columns, in any order (a line starting with '#' is a comment), are `speed_m_s` (or
    `speed_mm_s`) and `force_n`. Returns the dict of `identify_friction`
    with `file` (the path as given) and the data read, in SI: `speed_m_s`
    and `force_n`, each (N,).

    A file that cannot be read raises OSError (e.g. FileNotFoundError); a
    malformed one ValueError with `file:line:column: what`; bad data or
    options ValueError naming the file and the value.
    """

@final
class _Episode:
    """The Rust core of `stewart.gym.StewartEnv` (private)."""

    def __new__(cls, action: Literal["commands", "forces"], **options: Unpack[_Options]) -> _Episode: ...
    @property
    def rated_command(self) -> float: ...
    @property
    def force_range(self) -> tuple[float, float] | None: ...
    @property
    def period(self) -> float: ...
    def reset(self, seed: int) -> NDArray[np.float64]: ...
    def step(self, action: ArrayLike) -> tuple[NDArray[np.float64], float, float, float, float, bool, bool]: ...

def _design_search_part(
    theta_s_rad: float,
    theta_s_deg: float | None,
    massless_legs: bool,
    height: ArrayLike | None,
    stroke: ArrayLike | None,
    base_radius: ArrayLike | None,
    platform_radius: ArrayLike | None,
    options: Mapping[str, Any] | None,
) -> str:
    """One part of `design_search(executor=...)`, run on a worker (private)."""
