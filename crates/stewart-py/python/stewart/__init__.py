"""Simulator and controller toolkit for electrohydraulic Stewart-Gough platforms.

SI units everywhere (m, rad, N, Pa, A); quaternions in (w, x, y, z) order.
The algorithms live in the Rust crates stewart-core and stewart-sim; this
package wraps them.

- kinematics: `Geometry`, `Pose`, `FkSolution`;
- the plant: `Plant`, `State`, `StateRate`, `Measurement`; linear models
  (`Plant.linearize`, and `state_space` for python-control) and the
  hydraulic natural frequencies (`Plant.natural_frequencies`);
- desired motions: `Trajectory`, `DesiredMotion`;
- controllers: `ModelBasedController`, `PidController`, `Command`;
- closed-loop runs: `simulate`, `simulate_many` (Rust threads, or any
  `concurrent.futures.Executor`: a process pool, a Dask cluster),
  `default_options`, `Run` (picklable; `to_pandas`, `to_xarray`);
- frequency response by sine tests: `frequency_response` (gain and phase),
  and the linearised closed loop's: `linear_frequency_response`;
- sweeps as tables: `sweep` (a grid or samples of options, one row per run);
- option tables: `option_table` (names, types, units, defaults, docs);
- design after Bose et al.: `design` (the sizing report), `design_search`
  (the layout search), both `Report`s (dicts whose keys are attributes,
  of the typed kinds in `stewart.reports`);
- identification: `identify_valve`, `identify_friction`, and
  `identify_valve_csv`, `identify_friction_csv` for CSV files;
- exceptions: `StewartError` and its subclasses `ConvergenceError`,
  `SingularityError`, `LimitError`, `SimulationError`.
"""

from ._stewart import (
    Command,
    ConvergenceError,
    DesiredMotion,
    FkSolution,
    Geometry,
    LimitError,
    Measurement,
    ModelBasedController,
    PidController,
    Plant,
    Pose,
    Run,
    SimulationError,
    SingularityError,
    State,
    StateRate,
    StewartError,
    Trajectory,
    __version__,
    default_options,
    option_table,
    design,
    design_search,
    frequency_response,
    linear_frequency_response,
    identify_friction,
    identify_friction_csv,
    identify_valve,
    identify_valve_csv,
    simulate,
    simulate_many,
)
from . import reports
from ._linear import state_space
from .reports import Report
from ._sweep import sweep

__all__ = [
    "Command",
    "Report",
    "ConvergenceError",
    "DesiredMotion",
    "FkSolution",
    "Geometry",
    "LimitError",
    "Measurement",
    "ModelBasedController",
    "PidController",
    "Plant",
    "Pose",
    "Run",
    "SimulationError",
    "SingularityError",
    "State",
    "StateRate",
    "StewartError",
    "Trajectory",
    "__version__",
    "default_options",
    "option_table",
    "design",
    "design_search",
    "frequency_response",
    "linear_frequency_response",
    "identify_friction",
    "identify_friction_csv",
    "identify_valve",
    "identify_valve_csv",
    "simulate",
    "simulate_many",
    "state_space",
    "sweep",
]
