#!/usr/bin/env bash
# The project's one test command: Rust tests, the Python wheel, Python tests.
#
# Needs only a Rust toolchain and Python >= 3.11 with pip. Creates .venv at the
# repository root when it is missing and installs the Python test tools there.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

started=$SECONDS

stage() {
    printf '\n==> [%4d s] %s\n' "$((SECONDS - started))" "$*"
}

stage "python environment (.venv)"
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
venv_python="$root/.venv/bin/python"
# numpy 2.5 needs Python >= 3.12; 2.4 is the last line for 3.11
"$venv_python" -m pip install --quiet --disable-pip-version-check \
    'maturin>=1.16,<1.17' \
    'numpy>=2,<2.5' \
    'pytest>=9,<10' \
    'mcap==1.6.0' \
    'mcap-protobuf-support==0.6.0' \
    'protobuf==7.37.0' \
    'websockets>=17,<18' \
    'scipy>=1.13,<2' \
    'mypy>=2.4,<2.5' \
    'matplotlib>=3.8,<4' \
    'hypothesis>=6.100,<7' \
    'tqdm>=4.66,<5' \
    'dask>=2026.8,<2027' \
    'distributed>=2026.8,<2027' \
    'pandas>=3.1,<4' \
    'pandas-stubs>=3.1,<3.2' \
    'xarray>=2026.9,<2027' \
    'gymnasium>=1.4,<1.5' \
    'fmpy==0.3.32' \
    'control>=0.10.2,<0.11'
"$venv_python" -c 'import sys, numpy; print(f"python {sys.version.split()[0]}, numpy {numpy.__version__}")'

# any cargo build of pyo3 targets the venv's interpreter, as maturin's does
export PYO3_PYTHON="$venv_python"
# keep tool caches out of the work tree
export MYPY_CACHE_DIR="$root/target/mypy-cache"

stage "cargo test --workspace"
cargo test --workspace

stage "the release CLI and the FMUs' shared library beside it (the Python tests compare their runs with the CLI's and export FMUs)"
cargo build --release -p stewart-sim --bin stewart
cargo build --release -p stewart-ffi

stage "every cargo and stewart command of README.md, as written"
"$venv_python" scripts/readme_commands.py

stage "build and install the Python package (release)"
"$venv_python" -m pip install --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps \
    ./crates/stewart-py

stage "python stubs: match the extension (stubtest), type-check the tests and examples (mypy --strict)"
"$venv_python" -m mypy.stubtest stewart
"$venv_python" -m mypy --strict crates/stewart-py/tests examples/paper_reproduction.py examples/monte_carlo.py examples/sweep_gains.py \
    examples/law_comparison.py examples/bode.py

stage "pytest -W error crates/stewart-py/tests (with the examples, Ctrl-C and CLI comparisons)"
"$venv_python" -m pytest -W error crates/stewart-py/tests

stage "all tests passed in $((SECONDS - started)) s"
