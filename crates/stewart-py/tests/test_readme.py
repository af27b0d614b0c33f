"""The README's Python examples run as written."""

from __future__ import annotations

import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[3] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)


def test_readme_python_examples_run(capsys: pytest.CaptureFixture[str]) -> None:
    assert BLOCKS, "README.md has no python example"
    for index, block in enumerate(BLOCKS):
        exec(compile(block, f"README.md python block {index}", "exec"), {})
    out = capsys.readouterr().out
    # the outputs the quick start promises
    assert "Pose(position=[0.0, 0.0, 1.26], quaternion=[1.0, 0.0, 0.0, 0.0])" in out
    assert "no pose: 50 iterations" in out
    assert "RMS position error after 1 s: 0.0" in out  # observer-force-loop: below 0.1 mm
    assert "held at z = 1.27" in out
    assert "['Run', 'Run', 'Run', 'Run', 'ValueError']" in out
