"""`stewart.Report`: the results of design, design_search and the
identifications, with attribute access over their JSON layout."""

from __future__ import annotations

from typing import Any


def _wrap(value: Any) -> Any:
    if isinstance(value, dict) and not isinstance(value, Report):
        return Report(value)
    if isinstance(value, list):
        return [_wrap(v) for v in value]
    return value


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


class Report(dict[str, Any]):
    """A result as a dict of the CLI's `--json` layout whose keys are also
    attributes, at every level: `report.motions.heave.peak_leg_force_n` is
    `report["motions"]["heave"]["peak_leg_force_n"]` (keys that are not
    identifiers, such as the runs' "surge+", by item only). It is a dict, so
    `json.dumps` (of the parts without numpy arrays), `dict(report)` and
    item access work as before; `to_dict()` gives plain nested dicts and
    lists."""

    # public as stewart.Report, and pickled by that name
    __module__ = "stewart"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        for key, value in list(self.items()):
            self[key] = _wrap(value)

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
