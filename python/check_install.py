#!/usr/bin/env python3
"""Packaging check (ctest python_install, label install): `cmake --install --component python`
into a fresh prefix, and `pip install --no-build-isolation .` into a fresh virtual environment,
offline; each must give an importable dyntraj of the project's version, outside the source tree.
The pip build reuses the configured build tree (DYNTRAJ_CMAKE_BUILD_DIR), so it only packages.

usage: check_install.py SOURCE_DIR BUILD_DIR WORK_DIR VERSION"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

source, build, work, version = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
if work.exists():
    shutil.rmtree(work)
work.mkdir(parents=True)
env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
PROBE = "import dyntraj, sys; print(dyntraj.__version__); print(dyntraj.__file__)"


def run(args, **extra):
    print("+", " ".join(map(str, args)), flush=True)
    p = subprocess.run(list(map(str, args)), cwd=work, env={**env, **extra}, capture_output=True,
                       text=True, timeout=600)
    if p.returncode != 0:
        sys.exit(f"exit {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p


def check(python, where, **extra):
    out = run([python, "-c", PROBE], **extra).stdout.split("\n")
    assert out[0] == version, f"version {out[0]!r}, expected {version!r}"
    assert Path(out[1]).resolve().is_relative_to(where.resolve()), f"imported from {out[1]}"
    assert (Path(out[1]).parent / "_dyntraj.pyi").exists(), "type stubs not installed"
    print(f"ok: dyntraj {out[0]} from {out[1]}")


# 1. cmake --install of the python component into a fresh prefix, found through PYTHONPATH.
prefix = work / "prefix"
run(["cmake", "--install", build, "--component", "python", "--prefix", prefix])
site = [p.parent.parent for p in prefix.rglob("dyntraj/__init__.py")]
assert len(site) == 1, f"expected one installed package, found {site}"
check(sys.executable, prefix, PYTHONPATH=str(site[0]))

# 2. pip, offline, into a venv that sees the system's numpy.
venv = work / "venv"
run([sys.executable, "-m", "venv", "--system-site-packages", venv])
run([venv / "bin" / "python", "-m", "pip", "install", "--no-build-isolation", "--no-index",
     "--disable-pip-version-check", source], DYNTRAJ_CMAKE_BUILD_DIR=str(build))
check(venv / "bin" / "python", venv)
