"""stewart.design, design_search and the identifications: keys, arrays, equality with the CLI, errors."""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
from typing import Any

import numpy as np
import pytest

import stewart
from conftest import ticks_while

REPO = pathlib.Path(__file__).resolve().parents[3]
CLI = REPO / "target" / "release" / "stewart"
DATA = REPO / "examples" / "data"
AXES = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
LPM = 1e-3 / 60.0  # 1 L/min in m³/s
LPM_PER_SQRT_BAR = LPM / math.sqrt(1e5)  # 1 L/min/√bar in m³/(s √Pa)


def cli_json(*args: str) -> tuple[dict[str, Any], int]:
    """The CLI's JSON object and exit status (1: printed, but some check failed)."""
    p = subprocess.run([str(CLI), *args, "--json"], capture_output=True, text=True)
    assert p.returncode in (0, 1), p.stderr
    out: dict[str, Any] = json.loads(p.stdout)
    return out, p.returncode


@pytest.fixture(scope="module")
def report() -> dict[str, Any]:
    return stewart.design()


# ---------------------------------------------------------------------------
# design


def test_report_keys(report: dict[str, Any]) -> None:
    assert set(report) == {
        "adequate", "assumptions", "bose_comparison", "checks", "command_unit", "motions", "natural_frequencies",
        "overall", "preset",
        "supply_pressure_bar", "supply_pressure_pa", "tank_pressure_pa", "theta_s_deg", "theta_sweep", "runs",
    }  # fmt: skip
    assert report["preset"] == "bose" and report["command_unit"] == "V"
    assert report["theta_s_deg"] == pytest.approx(5.0)
    assert list(report["motions"]) == sorted(AXES + ["overall"])
    for name, m in report["motions"].items():
        for key in [
            "stroke_m", "max_joint_angle_rad", "peak_leg_force_n", "peak_pressure_pa", "peak_valve_command_v",
            "peak_supply_flow_m3s", "peak_supply_flow_lpm", "peak_displaced_flow_lpm", "all_reachable",
        ]:  # fmt: skip
            assert key in m, (name, key)
        assert len(m["peak_leg_forces_n"]) == 6
        assert m["peak_supply_flow_lpm"] == pytest.approx(m["peak_supply_flow_m3s"] / LPM, rel=1e-12)
    assert report["overall"] == report["motions"]["overall"]
    for c in report["checks"]:
        assert set(c) == {"name", "unit", "required", "available", "upper_limit", "margin", "relative_margin", "ok"}
    assert report["adequate"] == all(c["ok"] for c in report["checks"])
    assert all(isinstance(a, str) for a in report["assumptions"]) and len(report["assumptions"]) > 5
    # [Bose]'s heave pump flow, and the θs sweep of the report
    assert report["bose_comparison"]["reported_peak_pump_flow_lpm"] == 49.91
    assert [c["theta_s_deg"] for c in report["theta_sweep"]] == pytest.approx(range(2, 29, 2))


@pytest.mark.parametrize(
    ("kwargs", "flags"),
    [
        ({}, ["--preset", "bose"]),
        (
            {"theta_s_deg": 10.0, "dt": 2e-3, "pump_flow_lpm": 60.0, "cylinder_rated_pressure_bar": 100.0,
             "massless_legs": True, "one_direction": True},
            ["--theta-s-deg", "10", "--dt", "2e-3", "--pump-flow-lpm", "60", "--cylinder-rated-pressure-bar", "100",
             "--massless-legs", "--one-direction"],
        ),  # fmt: skip
        ({"preset": "davliakos2008", "dt": 5e-3}, ["--preset", "davliakos2008", "--dt", "5e-3"]),
    ],
)
def test_design_equals_the_cli(kwargs: dict[str, Any], flags: list[str]) -> None:
    cli, status = cli_json("design", *flags)
    ours = stewart.design(**kwargs)
    runs = ours.pop("runs")
    # every value of the CLI's object, bit for bit (the same code behind both)
    assert ours == cli
    assert status == (0 if ours["adequate"] else 1)
    assert len(runs) == (6 if kwargs.get("one_direction") else 12)


def test_runs_layout(report: dict[str, Any]) -> None:
    runs = report["runs"]
    assert list(runs) == [f"{a}{d}" for a in AXES for d in "+-"]
    per_leg = [
        "lengths", "piston_positions", "base_joint_angles", "platform_joint_angles", "leg_speeds",
        "leg_accelerations", "leg_forces", "friction_forces", "piston_forces", "transverse_forces",
        "platform_joint_forces", "base_joint_forces", "cap_pressures", "rod_pressures", "commands", "cap_flows",
        "rod_flows", "valve_supply_flows", "valve_tank_flows",
    ]  # fmt: skip
    totals = ["supply_flow", "displaced_flow", "supply_pressure", "hydraulic_power"]
    for name, run in runs.items():
        n = len(run["time"])
        assert n > 100, name
        assert set(run) == {"axis", "direction", "time", "position", "orientation_wxyz", "reachable", *per_leg, *totals}
        assert run["axis"] == name[:-1] and run["direction"] == (1.0 if name.endswith("+") else -1.0)
        shapes = {"time": (n,), "position": (n, 3), "orientation_wxyz": (n, 4)}
        shapes |= {k: (n, 6) for k in per_leg} | {k: (n,) for k in totals}
        for key, shape in shapes.items():
            a = run[key]
            assert isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64, (name, key)
            assert a.flags.c_contiguous and np.isfinite(a).all(), (name, key)
        assert run["reachable"].shape == (n, 6) and run["reachable"].dtype == np.bool_
        assert run["time"][0] == 0.0 and np.all(np.diff(run["time"]) > 0)
        np.testing.assert_allclose(np.linalg.norm(run["orientation_wxyz"], axis=1), 1.0, atol=1e-12)
        ps = report["supply_pressure_pa"]
        np.testing.assert_allclose(run["hydraulic_power"], (ps - report["tank_pressure_pa"]) * run["supply_flow"])
    # the arrays are the series the summary was made of
    for axis in AXES:
        both = [runs[axis + "+"], runs[axis + "-"]]
        m = report["motions"][axis]
        cat = {k: np.concatenate([r[k] for r in both]) for k in ["lengths", "leg_forces", "commands", "supply_flow"]}
        assert np.max(np.abs(cat["commands"])) == m["peak_valve_command_v"]
        assert np.max(cat["supply_flow"]) == m["peak_supply_flow_m3s"]
        np.testing.assert_array_equal(np.max(np.abs(cat["leg_forces"]), axis=0), m["peak_leg_forces_n"])
        stroke = np.max(np.max(cat["lengths"], axis=0) - np.min(cat["lengths"], axis=0))
        assert stroke == pytest.approx(m["stroke_m"], rel=1e-12)


def test_one_direction_runs_only_plus() -> None:
    r = stewart.design(one_direction=True, dt=5e-3)
    assert list(r["runs"]) == [a + "+" for a in AXES]


def test_design_releases_the_gil() -> None:
    ticks, _ = ticks_while(lambda: (stewart.design(), stewart.design()))
    assert ticks >= 20, ticks


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"preset": "nope"}, ValueError, "invalid preset = nope: expected one of bose, davliakos2008"),
        ({"preset": "davliakos2008", "theta_s_deg": 5.0}, ValueError, "invalid theta_s_deg = 5: applies only to the bose"),
        ({"theta_s_deg": 0.0}, ValueError, r"invalid theta_s_deg = 0: must be in \(0, 60\)"),
        ({"theta_s_deg": 60.0}, ValueError, "invalid theta_s_deg = 60"),
        ({"dt": 0.0}, ValueError, "invalid dt = 0: must be finite and > 0"),
        ({"dt": 0.2}, ValueError, "invalid dt = 0.2: must be at most 0.1 s"),
        ({"dt": math.nan}, ValueError, "invalid dt = NaN"),
        ({"pump_flow_lpm": 0.0}, ValueError, "invalid pump_flow_lpm = 0: must be finite and > 0"),
        ({"pump_flow_lpm": math.inf}, ValueError, "invalid pump_flow_lpm = inf"),
        ({"cylinder_rated_pressure_bar": -1.0}, ValueError, "invalid cylinder_rated_pressure_bar = -1"),
        ({"dt": "fast"}, TypeError, "dt: expected a number, got str"),
        ({"massless_legs": 1}, TypeError, "massless_legs: expected bool, got int"),
        ({"theta_s": 0.1}, ValueError, "unknown option 'theta_s'; expected one of preset, theta_s_deg, dt"),
        ({"search": True}, ValueError, "unknown option 'search'"),
    ],
)
def test_design_errors(kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        stewart.design(**kwargs)


# ---------------------------------------------------------------------------
# design_search


@pytest.mark.parametrize("criterion", ["least-pump-flow", "least-stroke"])
def test_search_equals_the_cli(criterion: str) -> None:
    cli = cli_json("design", "--search", "--criterion", criterion)[0]["search"]
    ours = stewart.design_search(criterion=criterion)  # type: ignore[arg-type]
    assert set(ours) == {"criterion", "candidates", "feasible", "best_index", "best", "pareto_by_theta_s"}
    assert ours["criterion"] == cli["criterion"] == criterion
    assert len(ours["candidates"]) == cli["candidates"] == 14 * 5 * 5
    assert ours["feasible"] == cli["feasible"] == sum(c["feasible"] for c in ours["candidates"])
    assert ours["best"] == cli["best"] == ours["candidates"][ours["best_index"]]
    assert ours["pareto_by_theta_s"] == cli["pareto_by_theta_s"]
    assert ours["candidates"][0] == cli["pareto_by_theta_s"][0] or not ours["candidates"][0]["feasible"]
    assert set(ours["best"]) == set(ours["candidates"][0])


def test_search_joint_radii_equal_the_cli() -> None:
    cli = cli_json("design", "--search", "--search-joint-radii", "--search-dt", "0.02")[0]["search"]
    ours = stewart.design_search(search_joint_radii=True, search_dt=0.02)
    assert len(ours["candidates"]) == cli["candidates"] == 9 * 14 * 5 * 5
    assert ours["best"] == cli["best"] and ours["pareto_by_theta_s"] == cli["pareto_by_theta_s"]


def test_search_custom_grid() -> None:
    r = stewart.design_search(theta_s_values_deg=[4.0, 10.0], height=[0.9], stroke=(0.3, 0.4))
    cands = r["candidates"]
    assert [c["theta_s_deg"] for c in cands] == pytest.approx([4, 4, 10, 10])
    assert [c["stroke_m"] for c in cands] == [0.3, 0.4, 0.3, 0.4]
    assert all(c["height_m"] == 0.9 and c["base_radius_m"] == 0.5 and c["platform_radius_m"] == 0.3 for c in cands)
    feasible = [c for c in cands if c["feasible"]]
    assert feasible and r["best"] == min(feasible, key=lambda c: c["peak_displaced_flow_m3s"])
    # a stroke far too short: nothing feasible, no pick
    none = stewart.design_search(theta_s_values_deg=[6.0], height=[0.9], stroke=[0.05], massless_legs=True)
    assert none["best"] is None and none["best_index"] is None and none["feasible"] == 0
    assert none["pareto_by_theta_s"] == [] and "beyond an end" in none["candidates"][0]["violations"][0]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"criterion": "cheapest"}, ValueError, "invalid criterion = cheapest: expected one of least-pump-flow"),
        ({"height": []}, ValueError, "height: is empty"),
        ({"stroke": [[0.3]]}, ValueError, r"stroke: expected shape \(N,\), got \(1, 1\)"),
        ({"theta_s_values_deg": [math.nan]}, ValueError, "theta_s_values_deg: element 0 is NaN"),
        ({"base_radius": "wide"}, ValueError, "base_radius: cannot be read as an array of floats"),
        ({"theta_s_deg": -5.0}, ValueError, "invalid theta_s_deg = -5"),
        ({"search_dt": 0.0}, ValueError, "invalid search_dt = 0"),
        ({"dead_length": -1.0}, ValueError, "invalid dead_length = -1"),
        ({"leg_diameter": math.nan}, ValueError, "invalid leg_diameter = NaN"),
    ],
)
def test_search_errors(kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        stewart.design_search(**kwargs)


# ---------------------------------------------------------------------------
# valve identification


def valve_catalogue(rng: np.random.Generator, cv: float, cl: float, e0: float = 0.5) -> tuple[np.ndarray, ...]:
    """Catalogue points from [Bose] eq. 17 with 0.05 L/min of noise: (Δp [Pa], e [V], Q [m³/s])."""
    grid_dp, grid_e = np.meshgrid([10e5, 35e5, 70e5], np.linspace(1.0, 10.0, 10))
    dp, e = grid_dp.ravel(), grid_e.ravel()
    q = (cv * np.maximum(e - e0, 0.0) + 2 * cl) * np.sqrt(dp / 2) + rng.normal(0.0, 0.05 * LPM, dp.size)
    return dp, e, q


def test_valve_recovers_known_coefficients(rng: np.random.Generator) -> None:
    cv, cl = 0.25 * LPM_PER_SQRT_BAR, 0.3 * LPM_PER_SQRT_BAR
    dp, e, q = valve_catalogue(rng, cv, cl)
    fit = stewart.identify_valve(dp, e, q)
    assert fit["leakage_model"] == "free" and fit["points"] == 30
    assert fit["flow_coefficient_si"] == pytest.approx(cv, rel=0.01)
    assert fit["leakage_coefficient_si"] == pytest.approx(cl, rel=0.05)
    assert fit["c_v_lpm_per_v_sqrt_bar"] == pytest.approx(fit["flow_coefficient_si"] / LPM_PER_SQRT_BAR, rel=1e-12)
    assert fit["c_l_lpm_per_sqrt_bar"] == pytest.approx(0.3, rel=0.05)
    assert 0 < fit["flow_coefficient_std_si"] < 0.01 * cv
    # the per-point values: residuals are the data less the model
    assert fit["predicted_m3s"].shape == (30,) and fit["residuals_m3s"].dtype == np.float64
    np.testing.assert_allclose(fit["residuals_m3s"], q - fit["predicted_m3s"], rtol=0, atol=1e-15)
    assert fit["residual_rms_m3s"] == pytest.approx(np.sqrt(np.mean(fit["residuals_m3s"] ** 2)), rel=1e-9)
    assert fit["residual_max_m3s"] == pytest.approx(np.max(np.abs(fit["residuals_m3s"])), rel=1e-9)
    assert fit["residual_rms_lpm"] == pytest.approx(0.05, rel=0.5)
    # lists and integer arrays are read as floats
    again = stewart.identify_valve(dp.astype(np.int64), list(e), q.tolist())
    assert again["flow_coefficient_si"] == pytest.approx(fit["flow_coefficient_si"], rel=1e-9)


def test_valve_leakage_tied_by_fraction(rng: np.random.Generator) -> None:
    cv, f, e0, emax = 0.27 * LPM_PER_SQRT_BAR, 0.2, 0.5, 10.0
    cl = f * cv * (emax - e0) / (2 * (1 - f))
    dp, e, q = valve_catalogue(rng, cv, cl)
    fit = stewart.identify_valve(dp, e, q, leakage_fraction=f, dead_band=e0, max_command=emax)
    assert fit["leakage_model"] == "fraction"
    assert fit["flow_coefficient_si"] == pytest.approx(cv, rel=0.005)
    assert fit["leakage_fraction"] == pytest.approx(f, rel=1e-9)
    # c_l = κ c_v exactly, so its standard error is κ times that of c_v: known, not 0
    kappa = fit["leakage_coefficient_si"] / fit["flow_coefficient_si"]
    assert fit["leakage_coefficient_std_si"] == pytest.approx(kappa * fit["flow_coefficient_std_si"], rel=1e-12)
    assert fit["leakage_coefficient_std_si"] > 0
    # bounds on c_v bind
    capped = stewart.identify_valve(dp, e, q, flow_coefficient_min=0.0, flow_coefficient_max=0.2 * LPM_PER_SQRT_BAR)
    assert capped["flow_coefficient_si"] == pytest.approx(0.2 * LPM_PER_SQRT_BAR, rel=1e-9)


@pytest.mark.parametrize("flags", [[], ["--leakage-fraction", "0.2"], ["--dead-band", "0.8", "--max-command", "8"]])
def test_valve_csv_equals_the_cli(flags: list[str]) -> None:
    path = DATA / "valve_catalogue.csv"
    cli, status = cli_json("identify", "valve", str(path), *flags)
    assert status == 0
    kwargs: dict[str, Any] = {}
    if flags == ["--leakage-fraction", "0.2"]:
        kwargs = {"leakage_fraction": 0.2}
    elif flags:
        kwargs = {"dead_band": 0.8, "max_command": 8.0}
    ours = stewart.identify_valve_csv(path, **kwargs)
    assert set(ours) == set(cli) | {"residual_max_m3s", "predicted_m3s", "residuals_m3s", "pressure_drop_pa",
                                    "command_v", "flow_m3s"}  # fmt: skip
    for key in cli:
        assert ours[key] == cli[key], key
    # the data read, in SI, fit to the same coefficients through identify_valve
    n = cli["points"]
    assert ours["pressure_drop_pa"].shape == ours["command_v"].shape == ours["flow_m3s"].shape == (n,)
    same = stewart.identify_valve(ours["pressure_drop_pa"], ours["command_v"], ours["flow_m3s"], **kwargs)
    assert same["flow_coefficient_si"] == ours["flow_coefficient_si"]
    assert stewart.identify_valve_csv(str(path))["file"] == str(path)


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        (([[1e5]], [5.0], [1e-4]), {}, ValueError, r"pressure_drop: expected shape \(N,\), got \(1, 1\)"),
        (([1e5, 2e5], [math.nan, 5.0], [1e-4, 1e-4]), {}, ValueError, "command: element 0 is NaN"),
        (([1e5, 2e5, 3e5], [5.0, 5.0, 5.0], [1e-4, 1e-4]), {}, ValueError, "flow: has 2 values; pressure_drop has 3"),
        (([1e5, 2e5], [5.0], [1e-4, 1e-4]), {}, ValueError, "command: has 1 values; pressure_drop has 2"),
        ((object(), [5.0], [1e-4]), {}, TypeError, "pressure_drop: cannot be read as an array of floats"),
        ((["abc"], [5.0], [1e-4]), {}, ValueError, "pressure_drop: cannot be read as an array of floats"),
        (([1e5, -1e5], [5.0, 5.0], [1e-4, 1e-4]), {}, ValueError, r"invalid points\[1\].pressure_drop = -100000"),
        (([1e5, 1e5], [5.0, 5.0], [1e-4, -1e-4]), {}, ValueError, r"invalid points\[1\].flow = -0.0001"),
        (([1e5], [5.0], [1e-4]), {}, ValueError, "valve fit: 1 usable data points, need at least 2"),
        (([], [], []), {"leakage_fraction": 0.2}, ValueError, "valve fit: 0 usable data points, need at least 1"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"dead_band": -1.0}, ValueError, "invalid dead_band = -1"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"dead_band": 10.0}, ValueError, "must be below max_command = 10"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"max_command": 0.0}, ValueError, "invalid max_command = 0"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"leakage_fraction": 1.0}, ValueError, "invalid leakage_fraction = 1"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"flow_coefficient_min": 1e-3, "flow_coefficient_max": 0.0}, ValueError,
         "invalid flow_coefficient_max = 0: must be >= flow_coefficient_min = 0.001"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"flow_coefficient_min": 1e300}, ValueError,
         "invalid flow_coefficient_min = 1e300: must be at most 1e-2"),
        (([1e5] * 3, [5.0] * 3, [1e-4] * 3), {"flow_coefficient_max": (1.0,)}, TypeError,
         "flow_coefficient_max: expected a number, got tuple"),
    ],
)  # fmt: skip
def test_valve_errors(args: tuple[Any, ...], kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        stewart.identify_valve(*args, **kwargs)


# ---------------------------------------------------------------------------
# friction identification


def stribeck(v: np.ndarray, side: dict[str, float], vs: float, ve: float = 1e-3) -> np.ndarray:
    """docs/model.md §7: F = b v + (Fc + (Fs − Fc) exp(−(v/vs)²)) tanh(v/ve), magnitudes per side."""
    b, fc, fs = side["b"], side["fc"], side["fs"]
    return b * v + (fc + (fs - fc) * np.exp(-((v / vs) ** 2))) * np.tanh(v / ve)


EXTENSION = {"b": 800.0, "fc": 60.0, "fs": 240.0}
RETRACTION = {"b": 950.0, "fc": 20.0, "fs": 200.0}


def friction_samples(rng: np.random.Generator, vs: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Speeds 0.3 mm/s to 0.3 m/s on both sides, a few at rest, forces with 1 N of noise."""
    v = np.logspace(-3.5, -0.5, 40)
    speed = np.concatenate([v, -v, np.zeros(3)])
    force = np.concatenate([stribeck(v, EXTENSION, vs), stribeck(-v, RETRACTION, vs), np.zeros(3)])
    return speed, force + rng.normal(0.0, 1.0, speed.size)


def test_friction_recovers_known_parameters(rng: np.random.Generator) -> None:
    speed, force = friction_samples(rng)
    fit = stewart.identify_friction(speed, force)
    assert fit["samples"] == 83 and fit["extension"]["samples"] == fit["retraction"]["samples"] == 40
    for got, want in [(fit["extension"], EXTENSION), (fit["retraction"], RETRACTION)]:
        assert set(got) == {"viscous_n_s_m", "coulomb_n", "static_n", "viscous_std", "coulomb_std", "static_std",
                            "samples"}  # fmt: skip
        assert got["viscous_n_s_m"] == pytest.approx(want["b"], rel=0.02)
        assert got["coulomb_n"] == pytest.approx(want["fc"], abs=3.0)
        assert got["static_n"] == pytest.approx(want["fs"], rel=0.02)
        assert 0 < got["viscous_std"] < 0.02 * want["b"]
    assert fit["stribeck_speed_m_s"] == pytest.approx(0.01, rel=0.05)
    assert fit["regularisation_speed_m_s"] == 1e-3
    assert fit["residual_rms_n"] == pytest.approx(1.0, rel=0.3)
    # per-sample values; the samples at rest are kept (the model gives 0 there)
    assert fit["predicted_n"].shape == fit["residuals_n"].shape == (83,)
    np.testing.assert_allclose(fit["residuals_n"], force - fit["predicted_n"], rtol=0, atol=1e-12)
    assert np.all(fit["predicted_n"][-3:] == 0.0)
    # a given Stribeck speed is kept
    fixed = stewart.identify_friction(speed, force, stribeck_speed=0.02, regularisation_speed=2e-3)
    assert fixed["stribeck_speed_m_s"] == 0.02 and fixed["regularisation_speed_m_s"] == 2e-3
    narrow = stewart.identify_friction(speed, force, stribeck_speed_min=0.03, stribeck_speed_max=0.1)
    assert 0.03 * (1 - 1e-12) <= narrow["stribeck_speed_m_s"] <= 0.1 * (1 + 1e-12)


@pytest.mark.parametrize("flags", [[], ["--stribeck-speed", "0.01", "--regularisation-speed", "2e-3"]])
def test_friction_csv_equals_the_cli(flags: list[str]) -> None:
    path = DATA / "friction_samples.csv"
    cli, status = cli_json("identify", "friction", str(path), *flags)
    assert status == 0
    kwargs: dict[str, Any] = {"stribeck_speed": 0.01, "regularisation_speed": 2e-3} if flags else {}
    ours = stewart.identify_friction_csv(path, **kwargs)
    assert set(ours) == set(cli) | {"predicted_n", "residuals_n", "speed_m_s", "force_n"}
    for key in cli:
        assert ours[key] == cli[key], key
    same = stewart.identify_friction(ours["speed_m_s"], ours["force_n"], **kwargs)
    assert same["extension"] == ours["extension"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"regularisation_speed": 0.0}, "invalid regularisation_speed = 0"),
        ({"stribeck_speed": -1.0}, "invalid stribeck_speed = -1"),
        ({"stribeck_speed_min": 1.0, "stribeck_speed_max": 0.1}, "invalid stribeck_speed_max = 0.1: must be finite and > stribeck_speed_min = 1"),
        ({"stribeck_speed_min": 0.0}, "invalid stribeck_speed_min = 0: must be finite and > 0"),
    ],
)
def test_friction_option_errors(kwargs: dict[str, Any], match: str, rng: np.random.Generator) -> None:
    speed, force = friction_samples(rng)
    with pytest.raises(ValueError, match=match):
        stewart.identify_friction(speed, force, **kwargs)


def test_friction_data_errors() -> None:
    v = np.array([0.01, 0.02, 0.03, -0.01, -0.02, -0.03])
    f = 100 * np.sign(v) + 500 * v
    with pytest.raises(ValueError, match=r"retraction samples \(speed < 0\): 1 usable data points, need at least 3"):
        stewart.identify_friction(v[:4], f[:4])
    with pytest.raises(ValueError, match="force: has 5 values; speed has 6"):
        stewart.identify_friction(v, f[:5])
    with pytest.raises(ValueError, match="speed: element 2 is inf"):
        stewart.identify_friction(np.where(np.arange(6) == 2, np.inf, v), f)
    with pytest.raises(ValueError, match=r"force: expected shape \(N,\)"):
        stewart.identify_friction(v, f.reshape(2, 3))


# ---------------------------------------------------------------------------
# CSV files


def test_csv_file_errors(tmp_path: pathlib.Path) -> None:
    missing = tmp_path / "missing.csv"
    with pytest.raises(FileNotFoundError) as info:
        stewart.identify_valve_csv(missing)
    assert info.value.filename == str(missing) and info.value.strerror == "No such file or directory"
    with pytest.raises(IsADirectoryError):
        stewart.identify_friction_csv(tmp_path)
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"speed_m_s,force_n\n\xff\xfe\n")
    with pytest.raises(ValueError, match=f"^{bad}: cannot read: stream did not contain valid UTF-8"):
        stewart.identify_friction_csv(bad)
    bad.write_text("# points\npressure_drop_bar,command_v,flow_lpm\n10,abc,3\n")
    with pytest.raises(ValueError, match=f"^{bad}:3:2: cannot read 'abc' as a number$"):
        stewart.identify_valve_csv(bad)
    bad.write_text("speed_m_s\n0.1\n")
    with pytest.raises(ValueError, match=f"^{bad}:1: header lacks a column force_n"):
        stewart.identify_friction_csv(bad)
    bad.write_text("speed_m_s,force_n,extra\n")
    with pytest.raises(ValueError, match=f"^{bad}:1:3: unknown column 'extra'"):
        stewart.identify_friction_csv(bad)
    bad.write_text("pressure_drop_bar,command_v,flow_lpm\n0,5,3\n")
    with pytest.raises(ValueError, match=f"^{bad}:2: pressure drop 0 Pa must be > 0"):
        stewart.identify_valve_csv(bad)
    bad.write_text("")
    with pytest.raises(ValueError, match=f"^{bad}:1: no header line"):
        stewart.identify_valve_csv(bad)
    # readable, but the fit has too little to go on or a bad option: named with the file
    bad.write_text("pressure_drop_bar,command_v,flow_lpm\n10,5,3\n")
    with pytest.raises(ValueError, match=f"^{bad}: valve fit: 1 usable data points, need at least 2"):
        stewart.identify_valve_csv(bad)
    with pytest.raises(ValueError, match=f"^{bad}: invalid max_command = -1"):
        stewart.identify_valve_csv(bad, max_command=-1.0)
    bad.write_text("speed_mm_s,force_n\n1,1\n2,2\n3,3\n-1,-1\n")
    with pytest.raises(ValueError, match=f"^{bad}: retraction samples"):
        stewart.identify_friction_csv(bad)
