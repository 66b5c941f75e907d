"""The pip recipe of docs/python.md: without the `wheel` package (a python3 other than Debian's),
setup.py stops with a message that says what is missing and which interpreter to use, instead of
setuptools' "invalid command 'bdist_wheel'"."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# setup.py as pip runs it for the metadata step, in an interpreter where `import wheel` fails.
WITHOUT_WHEEL = ("import runpy, sys; sys.modules['wheel'] = None; setup = %r; "
                 "sys.argv = [setup, sys.argv[1], '--output-dir', sys.argv[2]]; "
                 "runpy.run_path(setup, run_name='__main__')")


@pytest.mark.parametrize("command", ["dist_info", "bdist_wheel"])
def test_setup_py_names_the_missing_wheel_package(command, tmp_path):
    code = WITHOUT_WHEEL % str(ROOT / "setup.py")
    p = subprocess.run([sys.executable, "-c", code, command, str(tmp_path)], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0
    assert "needs the `wheel` package" in p.stderr and "/usr/bin/python3 -m venv" in p.stderr, p.stderr
    assert "invalid command" not in p.stderr


def test_the_documented_recipe_names_debians_interpreter():
    text = (ROOT / "docs" / "python.md").read_text(encoding="utf-8")
    assert "/usr/bin/python3 -m venv --system-site-packages .venv" in text
    assert "\npython3 -m venv" not in text
