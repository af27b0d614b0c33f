"""`stewart.gym.StewartEnv`: a Gymnasium environment of the hydraulic platform.

Needs gymnasium (`pip install "stewart[gym]"`). The agent is the controller.
With `action="commands"` (the default) an action is the six valve commands
as fractions of the valve's rated command (in [-1, 1]; 1 is 40 mA for
davliakos2008, 10 V for bose), held for one control period. With
`action="forces"` the agent is the outer loop: an action is the six piston
forces, −1 and 1 the retracting and extending stall forces of the
controller's model (`A1 pT − A2 ps` and `A1 ps − A2 pT`), and the model-based
controller's inner loop (`ModelBasedController.follow_forces`: its current
law, by default observer-force-loop on leg lengths alone, its scheme and its
model errors, all from the options) sets the currents at the period's start
from the same measurement the agent observed; forces beyond a leg's
reachable band are clipped. Only the force-loop laws (observer-force-loop,
force-loop) hold a force level: `compressible` and `paper` set the current
from the leg speed and the force's rate, so a held force barely moves a leg
at rest (5.5e-5 m in 0.1 s under 400 N more per leg, against 17.5 mm with
observer-force-loop). An observation is what the sensors and the
trajectory give a controller, float64 of shape (30,):

- `[0:6]` measured leg lengths [m], `[6:12]` leg speeds [m/s] (with the
  options' sensor noise and resolution);
- `[12:24]` chamber pressures [Pa absolute], cap and rod of legs 1–6
  (`pressures.reshape(6, 2)`);
- `[24:27]` the position error `p_des − p` [m] and `[27:30]` the
  orientation error `log(R_des Rᵀ)` as a rotation vector [rad], in W.

The reward of a step is `−(position_weight |e_p| + orientation_weight |e_o|
+ power_weight P)` after the period, P the mean hydraulic power over it [W].
An episode is the run `simulate(**options)` would make, from the same
option table (preset, scenario, duration, dt, control rate, sensors): it is
truncated at the scenario's `duration`, and terminated if the plant state
becomes non-finite. `reset(seed=...)` seeds the sensor noise.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np

from . import _stewart

if importlib.util.find_spec("gymnasium") is None:
    raise ImportError(
        "stewart.gym needs gymnasium, which is not installed: pip install 'stewart[gym]' (or pip install gymnasium)"
    )

import gymnasium  # noqa: E402
from gymnasium import spaces  # noqa: E402

OBSERVATION_SIZE = 30
# finite bounds beyond anything a platform reaches before its state diverges:
# lengths 0-10 m, speeds ±100 m/s, pressures 0-1 GPa, errors ±10 m and ±π rad
OBSERVATION_HIGH = np.array([10.0] * 6 + [100.0] * 6 + [1e9] * 12 + [10.0] * 3 + [np.pi] * 3)
OBSERVATION_LOW = np.array([0.0] * 6 + [-100.0] * 6 + [0.0] * 12 + [-10.0] * 3 + [-np.pi] * 3)


class StewartEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """The platform as a Gymnasium environment (see the module's docstring).

    `StewartEnv(options=None, *, action="commands", position_weight=100.0,
    orientation_weight=10.0, power_weight=1e-4)`: `options` are
    `simulate`'s keywords (default: a 2 s episode of the paper's motion on
    davliakos2008 at 1 kHz); bad ones raise as `simulate` does. `action` is
    "commands" or "forces" (a plant the model-based controller cannot
    drive, such as bose's proportional valves, raises ValueError for
    "forces"). The weights are per m, per rad and per W.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        options: Mapping[str, Any] | None = None,
        *,
        action: Literal["commands", "forces"] = "commands",
        position_weight: float = 100.0,
        orientation_weight: float = 10.0,
        power_weight: float = 1e-4,
    ) -> None:
        super().__init__()
        self.options: dict[str, Any] = dict({"duration": 2.0} if options is None else options)
        if action not in ("commands", "forces"):
            raise ValueError(f"invalid action = {action!r}: expected 'commands' or 'forces'")
        self.action = action
        self._episode = _stewart._Episode(action, **self.options)
        # the piston forces [N] of force actions -1 and 1 (None for commands)
        self.force_range: tuple[float, float] | None = self._episode.force_range
        # an action a in [-1, 1] is offset + scale * a
        if self.force_range is None:
            self._offset, self._scale = 0.0, float(self._episode.rated_command)
        else:
            low, high = self.force_range
            self._offset, self._scale = 0.5 * (high + low), 0.5 * (high - low)
        self._weights = (float(position_weight), float(orientation_weight), float(power_weight))
        self.control_period = float(self._episode.period)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(6,), dtype=np.float64)
        self.observation_space = spaces.Box(OBSERVATION_LOW, OBSERVATION_HIGH, dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        # the sensor noise of the episode, drawn from the environment's seeded generator
        noise_seed = int(self.np_random.integers(0, 2**63))
        observation = self._episode.reset(noise_seed)
        return observation, {"time": 0.0}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        command = self._offset + self._scale * np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        observation, e_p, e_o, power, time, terminated, truncated = self._episode.step(command)
        wp, wo, ww = self._weights
        reward = -(wp * e_p + wo * e_o + ww * power)
        info = {"time": time, "position_error_m": e_p, "orientation_error_rad": e_o, "power_w": power}
        return observation, reward, terminated, truncated, info
