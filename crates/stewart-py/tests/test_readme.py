"""The README's Python examples run as written."""

from __future__ import annotations

import pathlib
import re

import pytest

import stewart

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
    assert "A (24, 24) B (24, 6) C (12, 24)" in out
    assert "lowest: 11.045 Hz surge" in out


def test_readme_natural_frequencies_are_the_code_s() -> None:
    # the table of the analysis section, row by row, against Plant.natural_frequencies at neutral
    rows = re.findall(r"^\| (davliakos2008|bose) \| (.*) \|$", README.read_text(), flags=re.MULTILINE)
    assert [r[0] for r in rows] == ["davliakos2008", "bose"]
    for preset, cells in rows:
        modes = stewart.Plant.preset(preset).natural_frequencies()
        listed = []
        for cell in cells.split(" | "):
            f = float(cell.split(" Hz")[0])
            listed += [f] * (2 if "," in cell else 1)
        assert listed == [round(float(f), 3) for f in modes["frequencies_hz"]], (preset, listed)
        for cell, k in zip(cells.split(" | "), [0, 2, 3, 4]):
            names = {n.strip() for n in cell.split(" Hz ")[1].split(",")}
            width = 2 if "," in cell else 1
            assert names == set(modes["dominant"][k : k + width]), (preset, cell)
