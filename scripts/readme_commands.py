#!/usr/bin/env python3
"""Run every `cargo` and `stewart` command of README.md's bash blocks as written.

Each command runs at the repository root, where the README says to paste
it, with the release CLI on PATH for the `stewart ...` lines; files the
commands create at the root (e.g. `stewart-run.mcap`) are removed afterwards.
The only change made to a command: `cargo install` gets `--root` into a
scratch directory under target/, so nothing is installed on the machine.
Exit status 1 names the first command that failed, with its output.
"""

from __future__ import annotations

import os
import pathlib
import re
import shlex
import shutil
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def commands(readme: str) -> list[str]:
    """The `cargo ...` and `stewart ...` commands of the bash blocks, continuation lines joined."""
    found = []
    for block in re.findall(r"```bash\n(.*?)```", readme, flags=re.DOTALL):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            if words and words[0] in ("cargo", "stewart"):
                found.append(" ".join(shlex.quote(w) for w in words))
    return found


def main() -> int:
    scratch = ROOT / "target" / "readme-commands"
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir(parents=True)
    env = dict(os.environ, PATH=f"{ROOT / 'target' / 'release'}{os.pathsep}{os.environ['PATH']}")
    env.setdefault("CARGO_TARGET_DIR", str(ROOT / "target"))
    todo = commands((ROOT / "README.md").read_text(encoding="utf-8"))
    before = set(ROOT.iterdir())
    if not todo:
        print("README.md has no cargo or stewart command", file=sys.stderr)
        return 1
    for command in todo:
        if command.startswith("cargo install"):
            command += f" --root {shlex.quote(str(scratch / 'install'))}"
        started = time.monotonic()
        done = subprocess.run(command, shell=True, cwd=ROOT, env=env, capture_output=True, text=True)
        print(f"{time.monotonic() - started:6.1f} s  exit {done.returncode}  {command}", flush=True)
        if done.returncode != 0:
            print(f"README command failed: {command}\n{done.stdout[-4000:]}{done.stderr[-4000:]}", file=sys.stderr)
            return 1
    for made in set(ROOT.iterdir()) - before:
        if made.is_file():
            made.unlink()
    installed = scratch / "install" / "bin" / "stewart"
    if any(c.startswith("cargo install") for c in todo) and not installed.is_file():
        print(f"`cargo install` did not install {installed}", file=sys.stderr)
        return 1
    print(f"{len(todo)} README commands passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
