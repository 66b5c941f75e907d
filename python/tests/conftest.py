"""Shared fixtures of the Python tests (ctest runs them: label python)."""
import json
import subprocess

import pytest

import dyntraj


def pytest_addoption(parser):
    parser.addoption("--dyntraj-cli", default="", help="path of the dyntraj program (CLI comparisons)")


@pytest.fixture(scope="session")
def cli(request):
    """Runs the dyntraj program: cli(args, stdin_text) -> (exit code, stdout, stderr)."""
    exe = request.config.getoption("--dyntraj-cli")
    if not exe:
        pytest.skip("no --dyntraj-cli given (the dyntraj program is not built)")

    def run(args, stdin=""):
        p = subprocess.run([exe] + list(args), input=stdin.encode(), capture_output=True, timeout=120)
        return p.returncode, p.stdout.decode(), p.stderr.decode()

    return run


@pytest.fixture
def cli_solve(cli):
    """Solves a JSON problem with `dyntraj solve -` and returns the parsed answer."""

    def solve(problem):
        code, out, err = cli(["solve", "-"], json.dumps(problem))
        assert code == 0, err
        return json.loads(out)

    return solve


def waypoints_of(problem):
    """dyntraj.Waypoint list for the waypoints of a CLI problem."""
    return [dyntraj.Waypoint(**w) for w in problem["waypoints"]]
