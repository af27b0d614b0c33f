"""The linear model as a python-control system (optional: python-control is not a dependency)."""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from ._stewart import Plant, State


def state_space(
    plant: Plant,
    state: State,
    commands: ArrayLike,
    outputs: str | list[str] | tuple[str, ...] = ("pose",),
    at_rest_forces: ArrayLike | None = None,
) -> Any:
    """`Plant.linearize` as a `control.StateSpace`, its states, inputs and
    outputs named as `Plant.linear_names` names them.

    Needs python-control (`pip install control`), which stewart does not
    require; ImportError without it.
    """
    try:
        import control  # type: ignore[import-untyped, import-not-found, unused-ignore]
    except ImportError as e:
        raise ImportError("stewart.state_space needs python-control: pip install control") from e
    a, b, c, d = plant.linearize(state, commands, outputs, at_rest_forces)
    states, inputs, names = plant.linear_names(outputs)
    return control.ss(a, b, c, d, states=states, inputs=inputs, outputs=names)
