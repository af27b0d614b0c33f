"""Runs as tables: Run.to_pandas, Run.to_xarray and stewart.sweep."""

from __future__ import annotations

import concurrent.futures
import json
import sys

import numpy as np
import pandas as pd
import pytest

import stewart

# the summary keys that are wall times: two runs of the same options differ in them
WALL = ["plant_time_fraction", "real_time_factor", "wall_time_s"]


@pytest.fixture(scope="module")
def run() -> stewart.Run:
    return stewart.simulate(duration=0.1, mismatch=0.05, mismatch_seed=2)


def test_to_pandas_columns(run: stewart.Run) -> None:
    df = run.to_pandas()
    legs = range(1, 7)
    expected = (
        [f"position_{a}_m" for a in "xyz"]
        + [f"desired_position_{a}_m" for a in "xyz"]
        + [f"position_error_{a}_m" for a in "xyz"]
        + [f"quaternion_{c}" for c in "wxyz"]
        + [f"desired_quaternion_{c}" for c in "wxyz"]
        + [f"orientation_error_{a}_rad" for a in "xyz"]
        + [f"estimated_position_error_{a}_m" for a in "xyz"]
        + [f"estimated_orientation_error_{a}_rad" for a in "xyz"]
        + [f"leg_length_{i}_m" for i in legs]
        + [f"leg_speed_{i}_m_s" for i in legs]
        + [f"command_{i}_A" for i in legs]
        + [f"leg_force_{i}_N" for i in legs]
        + [f"{c}_pressure_{i}_Pa" for i in legs for c in ("cap", "rod")]
        + [f"{c}_valve_flow_{i}_m3_s" for i in legs for c in ("cap", "rod")]
        + ["supply_flow_m3_s", "power_W", "saturated"]
    )
    assert list(df.columns) == expected
    assert df.index.name == "time_s" and len(df) == len(run)
    np.testing.assert_array_equal(df.index.to_numpy(), run.time)
    np.testing.assert_array_equal(df["leg_force_3_N"].to_numpy(), run.leg_forces[:, 2])
    np.testing.assert_array_equal(df["cap_pressure_2_Pa"].to_numpy(), run.pressures[:, 1, 0])
    np.testing.assert_array_equal(df["rod_valve_flow_6_m3_s"].to_numpy(), run.valve_flows[:, 5, 1])
    np.testing.assert_array_equal(df["quaternion_w"].to_numpy(), run.quaternion[:, 0])
    np.testing.assert_array_equal(df["orientation_error_z_rad"].to_numpy(), run.orientation_error[:, 2])
    # the run has a kinematic model error, so the two errors differ
    np.testing.assert_array_equal(df["estimated_position_error_y_m"].to_numpy(), run.estimated_position_error[:, 1])
    assert not np.array_equal(run.estimated_position_error, run.position_error)
    assert df["saturated"].dtype == bool


def test_bose_commands_are_volts() -> None:
    df = stewart.simulate(preset="bose", duration=0.02, controller="pid").to_pandas()
    assert "command_1_V" in df.columns and "command_1_A" not in df.columns


def test_to_xarray(run: stewart.Run) -> None:
    ds = run.to_xarray()
    assert dict(ds.sizes) == {"time": len(run), "axis": 3, "component": 4, "leg": 6, "chamber": 2}
    assert ds["pressure"].dims == ("time", "leg", "chamber")
    np.testing.assert_array_equal(ds["pressure"].sel(leg=2, chamber="rod").to_numpy(), run.pressures[:, 1, 1])
    np.testing.assert_array_equal(ds["position"].sel(axis="z").to_numpy(), run.position[:, 2])
    np.testing.assert_array_equal(ds["time"].to_numpy(), run.time)
    units = {name: ds[name].attrs.get("units") for name in ds.data_vars}
    assert units["pressure"] == "Pa" and units["leg_speed"] == "m/s" and units["valve_flow"] == "m^3/s"
    assert units["command"] == "A" and units["orientation_error"] == "rad" and units["saturated"] is None
    assert ds["time"].attrs["units"] == "s"
    assert json.loads(ds.attrs["options"]) == run.options()


@pytest.mark.parametrize("module, call", [("pandas", "to_pandas"), ("xarray", "to_xarray")])
def test_missing_extra_names_it(run: stewart.Run, monkeypatch: pytest.MonkeyPatch, module: str, call: str) -> None:
    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ImportError, match=rf"pip install 'stewart\[{module}\]'"):
        getattr(run, call)()


def test_sweep_grid_equals_simulate_many() -> None:
    base = {"duration": 0.1, "mismatch": 0.05, "mismatch_seed": 4}
    grid = {"natural_frequency": [20.0, 40.0], "damping": [0.7, 1.0, -1.0]}
    table = stewart.sweep(base, grid=grid)
    points = [(w, z) for w in grid["natural_frequency"] for z in grid["damping"]]
    runs = stewart.simulate_many([{**base, "natural_frequency": w, "damping": z} for w, z in points])
    assert list(table.columns[:2]) == ["natural_frequency", "damping"]
    assert list(table.columns[-2:]) == ["status", "error"]
    assert len(table) == 6
    for (w, z), (_, row), r in zip(points, table.iterrows(), runs):
        assert (row["natural_frequency"], row["damping"]) == (w, z)
        if z < 0:
            assert isinstance(r, ValueError)
            assert row["status"] == "ValueError" and "damping" in row["error"]
            assert np.isnan(row["rms_position_error_m"])
            continue
        assert isinstance(r, stewart.Run)
        assert row["status"] == "ok" and row["error"] == ""
        for key, value in r.summary().items():
            if key in WALL:
                continue
            if value is None:
                assert np.isnan(row[key]), key
            else:
                assert row[key] == value, key
    # a stiffer loop tracks better: the table is not a constant
    ok = table[table["status"] == "ok"]
    assert ok["rms_position_error_m"].nunique() == 4


def test_sweep_samples_on_an_executor() -> None:
    samples = [{"mismatch": 0.05, "mismatch_seed": k} for k in range(3)] + [{"controller": "pid"}]
    local = stewart.sweep({"duration": 0.1}, samples=samples)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        remote = stewart.sweep({"duration": 0.1}, samples=samples, executor=pool)
    assert list(local.columns[:3]) == ["mismatch", "mismatch_seed", "controller"]
    # an option a sample does not vary shows as the base's (None: not given)
    assert local["controller"].isna().tolist() == [True, True, True, False]
    assert local["controller"].iloc[3] == "pid"
    pd.testing.assert_frame_equal(local.drop(columns=WALL), remote.drop(columns=WALL))
    assert (local["status"] == "ok").all()


def test_sweep_arguments() -> None:
    with pytest.raises(ValueError, match="exactly one of grid= or samples="):
        stewart.sweep({}, grid={"damping": [1.0]}, samples=[{}])
    with pytest.raises(ValueError, match="exactly one of grid= or samples="):
        stewart.sweep({})
    with pytest.raises(ValueError, match="grid: 'damping' has no values"):
        stewart.sweep({}, grid={"damping": []})
    # one name where a list of names belongs would sweep its letters
    with pytest.raises(TypeError, match=r"grid: 'scenario' takes a list of values, not a str; write \['heave'\]"):
        stewart.sweep({}, grid={"scenario": "heave"})
