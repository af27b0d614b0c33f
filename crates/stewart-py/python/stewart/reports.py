"""The results of design, design_search and the identifications:
`stewart.Report` (a dict with attribute access over its JSON layout) and
its typed kinds, `DesignReport`, `SearchReport`, `ValveFit`, `FrictionFit`
and the parts they are made of."""

from __future__ import annotations

import typing
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class Report(dict[str, Any]):
    """A result as a dict of the CLI's `--json` layout whose keys are also
    attributes, at every level: `report.motions.heave.peak_leg_force_n` is
    `report["motions"]["heave"]["peak_leg_force_n"]` (keys that are not
    identifiers, such as the runs' "surge+", by item only). It is a dict, so
    `json.dumps` (of the parts without numpy arrays), `dict(report)` and
    item access work as before; `to_dict()` gives plain nested dicts and
    lists.

    The kinds below (`DesignReport`, `SearchReport`, `ValveFit`, …) declare
    their keys with types, so editors and type checkers know them; a key a
    kind marks optional is present only where its doc says."""

    # public as stewart.Report, and pickled by that name; the kinds by
    # stewart.reports.<name>
    __module__ = "stewart"
    # keys present only in some results (see each kind's doc)
    optional: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        kinds = _kinds(type(self))
        for key, value in list(self.items()):
            self[key] = _wrap(value, kinds.get(key, (Report, None)))

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"this result has no {name!r}; its keys are {sorted(self)}") from None

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | {k for k in self if k.isidentifier()})

    def to_dict(self) -> dict[str, Any]:
        """The same content as plain dicts and lists (numpy arrays as they are)."""
        out: dict[str, Any] = _plain(self)
        return out

    def __eq__(self, other: object) -> bool:
        """The same keys and values at every level, numpy arrays element by
        element and NaN equal to NaN: a pickled copy equals its original
        (the dict's own comparison stops at an array with numpy's
        "truth value of an array is ambiguous")."""
        if not isinstance(other, dict):
            return NotImplemented
        return _same(self, other)

    def __ne__(self, other: object) -> bool:
        equal = self.__eq__(other)
        return equal if equal is NotImplemented else not equal

    # a dict is not hashable, and neither is a report
    __hash__ = None


# How a key's value is wrapped: the class of its dicts, and for a mapping of
# names to results (`dict[str, Kind]`) the class of its values.
_Wrapping = tuple[type[Report], "type[Report] | None"]
_KINDS: dict[type[Report], dict[str, _Wrapping]] = {}


def _report_class(hint: Any) -> type[Report] | None:
    """The Report kind in an annotation (`Kind`, `list[Kind]`, `Kind | None`)."""
    if isinstance(hint, type) and issubclass(hint, Report):
        return hint
    for arg in typing.get_args(hint):
        found = _report_class(arg)
        if found is not None:
            return found
    return None


def _kinds(cls: type[Report]) -> dict[str, _Wrapping]:
    if cls not in _KINDS:
        kinds: dict[str, _Wrapping] = {}
        for key, hint in fields(cls).items():
            if typing.get_origin(hint) is dict:
                kinds[key] = (Report, _report_class(typing.get_args(hint)[1]))
            else:
                inner = _report_class(hint)
                if inner is not None:
                    kinds[key] = (inner, None)
        _KINDS[cls] = kinds
    return _KINDS[cls]


def fields(cls: type[Report]) -> dict[str, Any]:
    """The declared keys of a Report kind and their types."""
    return {k: v for k, v in typing.get_type_hints(cls, globalns=globals()).items() if k != "optional"}


def _wrap(value: Any, wrapping: _Wrapping) -> Any:
    cls, values = wrapping
    if isinstance(value, dict) and not isinstance(value, Report):
        if values is not None:
            value = {key: _wrap(item, (values, None)) for key, item in value.items()}
        return cls(value)
    if isinstance(value, list):
        return [_wrap(v, wrapping) for v in value]
    return value


def _same(a: Any, b: Any) -> bool:
    """Equal content, arrays by element, NaN equal to NaN."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
            return False
        if a.dtype.kind in "fc":
            return bool(np.array_equal(a, b, equal_nan=True))
        return bool(np.array_equal(a, b))
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    return bool(a == b)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


class Check(Report):
    """One adequacy check of `design`: `required` against `available` in
    `unit` (SI); `upper_limit` when `available` is a maximum."""

    name: str
    unit: str
    required: float
    available: float
    upper_limit: bool
    margin: float
    relative_margin: float
    ok: bool


class MotionPeaks(Report):
    """The peaks of one basic motion (both directions) or of all of them
    ("overall"), SI unless a key names its unit. The valve command's peak is
    `peak_valve_command_v` for a proportional valve and
    `peak_valve_command_a` for a servovalve."""

    optional = frozenset({"peak_valve_command_v", "peak_valve_command_a"})
    all_reachable: bool
    duration_s: float
    stroke_m: float
    min_length_m: float
    max_length_m: float
    min_clearance_m: float
    max_joint_angle_rad: float
    max_joint_angle_deg: float
    max_base_joint_angle_rad: float
    max_platform_joint_angle_rad: float
    min_leg_force_n: float
    max_leg_force_n: float
    peak_leg_force_n: float
    peak_leg_forces_n: list[float]
    peak_piston_force_n: float
    peak_transverse_force_n: float
    peak_base_joint_force_n: float
    peak_platform_joint_force_n: float
    peak_leg_speed_m_s: float
    peak_leg_acceleration_m_s2: float
    peak_pressure_pa: float
    peak_pressure_bar: float
    min_pressure_pa: float
    peak_valve_command_v: float
    peak_valve_command_a: float
    peak_cylinder_flow_m3s: float
    peak_supply_flow_m3s: float
    peak_supply_flow_lpm: float
    peak_displaced_flow_m3s: float
    peak_displaced_flow_lpm: float
    peak_hydraulic_power_w: float


class Motions(Report):
    """The six basic motions' peaks and their envelope, "overall"."""

    surge: MotionPeaks
    sway: MotionPeaks
    heave: MotionPeaks
    roll: MotionPeaks
    pitch: MotionPeaks
    yaw: MotionPeaks
    overall: MotionPeaks


class BoseComparison(Report):
    """The heave pump flow against the one [Bose] reports."""

    heave_peak_displaced_flow_lpm: float
    heave_peak_supply_flow_with_leakage_lpm: float
    reported_peak_pump_flow_lpm: float
    relative_difference: float


class Candidate(Report):
    """One layout of the search (or of the θs sweep): its grid values,
    whether it is feasible and why not (`violations`), and its figures."""

    theta_s_deg: float
    height_m: float
    stroke_m: float
    base_radius_m: float
    platform_radius_m: float
    feasible: bool
    violations: list[str]
    stroke_used_m: float
    min_clearance_m: float
    retracted_length_m: float
    max_base_joint_angle_rad: float
    max_platform_joint_angle_rad: float
    peak_displaced_flow_m3s: float
    peak_displaced_flow_lpm: float
    peak_piston_force_n: float
    min_leg_distance_m: float


class DesignRun(Report):
    """One analysed basic motion in one direction: its samples as arrays,
    (N,) or (N, k) with k = 3 (position), 4 (orientation) or 6 (legs)."""

    axis: str
    direction: float
    time: FloatArray
    position: FloatArray
    orientation_wxyz: FloatArray
    lengths: FloatArray
    piston_positions: FloatArray
    base_joint_angles: FloatArray
    platform_joint_angles: FloatArray
    leg_speeds: FloatArray
    leg_accelerations: FloatArray
    leg_forces: FloatArray
    friction_forces: FloatArray
    piston_forces: FloatArray
    transverse_forces: FloatArray
    platform_joint_forces: FloatArray
    base_joint_forces: FloatArray
    cap_pressures: FloatArray
    rod_pressures: FloatArray
    commands: FloatArray
    reachable: npt.NDArray[np.bool_]
    cap_flows: FloatArray
    rod_flows: FloatArray
    valve_supply_flows: FloatArray
    valve_tank_flows: FloatArray
    supply_flow: FloatArray
    displaced_flow: FloatArray
    supply_pressure: FloatArray
    hydraulic_power: FloatArray


class NaturalFrequencies(Report):
    """The hydraulic natural frequencies of `design`: the six at neutral
    (lowest first, each named by its dominant degree of freedom), the
    lowest over the analysed motions and where it occurs, and the control
    bandwidth they allow at `frequency_ratio` (`control_bandwidth_hz` is the
    one given for the check, None when none was)."""

    neutral_hz: list[float]
    neutral_dominant: list[str]
    lowest_hz: float
    lowest_dominant: str
    lowest_motion: str
    lowest_time_s: float
    frequency_ratio: float
    control_bandwidth_hz: float | None
    max_control_bandwidth_hz: float


class DesignReport(Report):
    """The result of `design`: see its doc. `theta_s_deg`,
    `bose_comparison` and `theta_sweep` are there for the bose preset only."""

    optional = frozenset({"theta_s_deg", "bose_comparison", "theta_sweep"})
    preset: str
    theta_s_deg: float
    command_unit: str
    supply_pressure_pa: float
    supply_pressure_bar: float
    tank_pressure_pa: float
    motions: Motions
    overall: MotionPeaks
    checks: list[Check]
    adequate: bool
    natural_frequencies: NaturalFrequencies
    bose_comparison: BoseComparison
    theta_sweep: list[Candidate]
    assumptions: list[str]
    runs: dict[str, DesignRun]


class SearchReport(Report):
    """The result of `design_search`: see its doc."""

    criterion: str
    candidates: list[Candidate]
    feasible: int
    best_index: int | None
    best: Candidate | None
    pareto_by_theta_s: list[Candidate]


class ValveFit(Report):
    """The result of `identify_valve`: see its doc. From a CSV file
    (`identify_valve_csv`) it also has `file` and the data read."""

    optional = frozenset({"file", "pressure_drop_pa", "command_v", "flow_m3s"})
    flow_coefficient_si: float
    leakage_coefficient_si: float
    flow_coefficient_std_si: float | None
    leakage_coefficient_std_si: float | None
    c_v_lpm_per_v_sqrt_bar: float
    c_l_lpm_per_sqrt_bar: float
    c_v_std_lpm_per_v_sqrt_bar: float | None
    c_l_std_lpm_per_sqrt_bar: float | None
    leakage_fraction: float
    leakage_model: str
    dead_band_v: float
    max_command_v: float
    points: int
    residual_rms_m3s: float
    residual_rms_lpm: float
    residual_max_lpm: float
    residual_max_m3s: float
    predicted_m3s: FloatArray
    residuals_m3s: FloatArray
    file: str
    pressure_drop_pa: FloatArray
    command_v: FloatArray
    flow_m3s: FloatArray


class FrictionSide(Report):
    """The fitted curve of one side of motion (extension or retraction)."""

    viscous_n_s_m: float
    coulomb_n: float
    static_n: float
    viscous_std: float | None
    coulomb_std: float | None
    static_std: float | None
    samples: int


class FrictionFit(Report):
    """The result of `identify_friction`: see its doc. From a CSV file
    (`identify_friction_csv`) it also has `file` and the data read."""

    optional = frozenset({"file", "speed_m_s", "force_n"})
    extension: FrictionSide
    retraction: FrictionSide
    stribeck_speed_m_s: float
    regularisation_speed_m_s: float
    samples: int
    residual_rms_n: float
    residual_max_n: float
    predicted_n: FloatArray
    residuals_n: FloatArray
    file: str
    speed_m_s: FloatArray
    force_n: FloatArray


KINDS: tuple[type[Report], ...] = (
    Check,
    MotionPeaks,
    Motions,
    BoseComparison,
    Candidate,
    DesignRun,
    NaturalFrequencies,
    DesignReport,
    SearchReport,
    ValveFit,
    FrictionSide,
    FrictionFit,
)
