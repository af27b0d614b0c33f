"""A Run as a pandas DataFrame or an xarray Dataset (`Run.to_pandas`,
`Run.to_xarray`); pandas and xarray are optional extras, imported here only."""

from __future__ import annotations

import importlib
import json
from typing import Any

import numpy as np

_AXES = ("x", "y", "z")
_COMPONENTS = ("w", "x", "y", "z")
_CHAMBERS = ("cap", "rod")
_LEGS = tuple(range(1, 7))


def require(module: str, extra: str, what: str) -> Any:
    """Import an optional dependency, or say which extra brings it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"{what} needs {module}, which is not installed: pip install 'stewart[{extra}]' (or pip install {module})"
        ) from e


def command_unit(run: Any) -> str:
    """A (V) for the proportional valve of the bose preset, else A."""
    return "V" if run.options()["preset"] == "bose" else "A"


def _variables(run: Any) -> list[tuple[str, tuple[str, ...], np.ndarray, str, str]]:
    """(name, dims, values, unit, description) of each series of `run`."""
    unit = command_unit(run)
    return [
        ("position", ("time", "axis"), run.position, "m", "centre-of-mass position in W"),
        ("desired_position", ("time", "axis"), run.desired_position, "m", "desired position in W"),
        ("position_error", ("time", "axis"), run.position_error, "m", "p_des - p"),
        ("quaternion", ("time", "component"), run.quaternion, "1", "orientation (w, x, y, z)"),
        ("desired_quaternion", ("time", "component"), run.desired_quaternion, "1", "desired orientation (w, x, y, z)"),
        ("orientation_error", ("time", "axis"), run.orientation_error, "rad", "log(R_des R^T) as a rotation vector in W"),
        (
            "estimated_position_error",
            ("time", "axis"),
            run.estimated_position_error,
            "m",
            "p_des minus the pose the controller used (its own FK under OEJF)",
        ),
        (
            "estimated_orientation_error",
            ("time", "axis"),
            run.estimated_orientation_error,
            "rad",
            "orientation error as the controller sees it, a rotation vector in W",
        ),
        ("leg_length", ("time", "leg"), run.leg_lengths, "m", "leg length"),
        ("leg_speed", ("time", "leg"), run.leg_speeds, "m/s", "leg speed"),
        ("command", ("time", "leg"), run.currents, unit, "valve command applied"),
        ("leg_force", ("time", "leg"), run.leg_forces, "N", "net axial leg force on the platform after friction"),
        ("pressure", ("time", "leg", "chamber"), run.pressures, "Pa", "chamber pressure, absolute"),
        ("valve_flow", ("time", "leg", "chamber"), run.valve_flows, "m^3/s", "flow into the cap chamber, out of the rod chamber"),
        ("supply_flow", ("time",), run.supply_flow, "m^3/s", "flow drawn from the supply"),
        ("power", ("time",), run.power, "W", "hydraulic power (ps - pT) Q_s"),
        ("saturated", ("time",), run.saturated, "", "the controller saturated at its last update"),
    ]


def _unit_suffix(unit: str) -> str:
    return {"m/s": "m_s", "m^3/s": "m3_s", "1": "", "": ""}.get(unit, unit)


def _column(name: str, labels: tuple[str, ...], unit: str) -> str:
    suffix = _unit_suffix(unit)
    return "_".join(p for p in (name, *labels, suffix) if p)


def run_to_pandas(run: Any) -> Any:
    """`Run.to_pandas()`."""
    pd = require("pandas", "pandas", "Run.to_pandas()")
    columns: dict[str, np.ndarray] = {}
    for name, dims, values, unit, _ in _variables(run):
        labels: dict[str, tuple[Any, ...]] = {"axis": _AXES, "component": _COMPONENTS, "leg": _LEGS, "chamber": _CHAMBERS}
        if dims == ("time",):
            columns[_column(name, (), unit)] = values
        elif dims[1:] == ("leg", "chamber"):
            for i, leg in enumerate(_LEGS):
                for j, chamber in enumerate(_CHAMBERS):
                    columns[_column(f"{chamber}_{name}", (str(leg),), unit)] = values[:, i, j]
        else:
            for i, label in enumerate(labels[dims[1]]):
                columns[_column(name, (str(label),), unit)] = values[:, i]
    return pd.DataFrame(columns, index=pd.Index(run.time, name="time_s"))


def run_to_xarray(run: Any) -> Any:
    """`Run.to_xarray()`."""
    xr = require("xarray", "xarray", "Run.to_xarray()")
    data = {
        name: (dims, values, {"units": unit, "long_name": description} if unit else {"long_name": description})
        for name, dims, values, unit, description in _variables(run)
    }
    coords = {
        "time": ("time", run.time, {"units": "s", "long_name": "simulated time"}),
        "axis": list(_AXES),
        "component": list(_COMPONENTS),
        "leg": list(_LEGS),
        "chamber": list(_CHAMBERS),
    }
    attrs = {"options": json.dumps(run.options()), "summary": json.dumps(run.summary())}
    return xr.Dataset(data, coords=coords, attrs=attrs)
