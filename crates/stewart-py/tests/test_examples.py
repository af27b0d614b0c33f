"""The examples in examples/ run and write their plots (short settings)."""

from __future__ import annotations

import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[3] / "examples"


def run(script: str, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], check=True, capture_output=True, text=True, timeout=300
    )
    return done.stdout


def test_paper_reproduction(tmp_path: pathlib.Path) -> None:
    out = run("paper_reproduction.py", "--out", str(tmp_path), "--duration", "2")
    assert "exact model" in out and "+5 % model error" in out
    for name in ("fig08_motion.png", "fig09_errors.png", "fig10_leg.png", "fig11_mismatch.png"):
        png = tmp_path / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_monte_carlo(tmp_path: pathlib.Path) -> None:
    out = run("monte_carlo.py", "--out", str(tmp_path), "--runs", "6", "--duration", "1.5", "--threads", "2")
    assert "6 runs × 1.5 s" in out and "0 failed" in out
    assert (tmp_path / "monte_carlo.png").read_bytes()[:4] == b"\x89PNG"


def test_monte_carlo_on_a_local_dask_cluster(tmp_path: pathlib.Path) -> None:
    out = run(
        "monte_carlo.py", "--out", str(tmp_path), "--runs", "4", "--duration", "1.5", "--dask", "--workers", "2", "--check"
    )
    assert "Dask: 2 workers at tcp://127.0.0.1:" in out and "ran on Dask" in out
    assert "the same as in Rust threads, bit for bit: yes" in out and "0 failed" in out
    assert (tmp_path / "monte_carlo.png").read_bytes()[:4] == b"\x89PNG"


def test_sweep_gains(tmp_path: pathlib.Path) -> None:
    out = run(
        "sweep_gains.py", "--out", str(tmp_path), "--duration", "1.5", "--omega", "20,40", "--zeta", "0.7,1.0",
        "--processes", "2", "--check",
    )
    assert "4 runs × 1.5 s" in out and "0 failed" in out and "best: ω_n = " in out
    assert "the same as simulate_many, bit for bit: yes" in out
    assert (tmp_path / "sweep_gains.png").read_bytes()[:4] == b"\x89PNG"


def test_bode(tmp_path: pathlib.Path) -> None:
    out = run("bode.py", "--out", str(tmp_path), "--frequencies", "1,40", "--settle", "0.2", "--periods", "1")
    assert "24 sine tests" in out and "force-loop" in out
    assert (tmp_path / "bode.png").read_bytes()[:4] == b"\x89PNG"
