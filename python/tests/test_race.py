"""race and sweep: the same rows as `dyntraj race`, and the same rows whatever the executor (C++
threads, a process pool, a Dask cluster of two workers on the loopback interface)."""
import concurrent.futures
import json
import math
import os

import pytest

import dyntraj

GRID = dict(speeds=[10.0], delays=[0.0, 0.5], strategies=["full", "ideal"], seeds=2, laps=1)
SUMMARY_KEYS = ["speed_limit", "delay", "strategy", "seed", "max_reference_speed",
                "mean_reference_speed", "max_speed", "mean_speed", "time_elapsed", "gates_passed",
                "gates_total", "success"]


@pytest.fixture(scope="module")
def rows():
    return dyntraj.sweep(**GRID)


def test_race_equals_the_cli(cli, tmp_path):
    code, out, err = cli(["race", "--laps", "1", "--speed", "12", "--delay", "0.3", "--strategy",
                          "full", "--modifier", "bump", "--seed", "3", "--no-plots", "--out",
                          str(tmp_path)])
    assert code == 0, err
    expected = json.loads(out)
    got = dyntraj.race(laps=1, speed=12, delay=0.3, strategy="full", modifier="bump", seed=3)
    assert list(got)[:len(SUMMARY_KEYS)] == SUMMARY_KEYS == list(expected)[:len(SUMMARY_KEYS)]
    for key in SUMMARY_KEYS + ["lap_times", "worst_gate_offset", "crashed"]:
        if isinstance(expected[key], list):
            assert got[key] == pytest.approx(expected[key], abs=1e-6), key
        elif isinstance(expected[key], float):
            assert got[key] == pytest.approx(expected[key], abs=1e-6), key  # printed to 1e-6
        else:
            assert got[key] == expected[key], key


def test_sweep_order_and_grid(rows):
    # full at both delays, ideal once (delay 0): (2 + 1) x 2 seeds, seeds innermost.
    assert [(r["delay"], r["strategy"], r["seed"]) for r in rows] == [
        (0.0, "full", 1), (0.0, "full", 2), (0.0, "ideal", 1), (0.0, "ideal", 2),
        (0.5, "full", 1), (0.5, "full", 2)]
    for r in rows:
        assert r["laps"] == 1 and r["speed_limit"] == 10.0 and 0.0 <= r["success"] <= 1.0
        assert r["success"] == pytest.approx(r["gates_passed"] / r["gates_total"])


def test_a_race_is_deterministic(rows):
    again = dyntraj.race(speed=10, delay=0.5, strategy="full", seed=2, laps=1)
    assert again == rows[-1]


def test_race_config_round_trips():
    config = dyntraj.race_config(speed=7, delay=0.25, strategy="lgm-only", modifier="bump", laps=2,
                                 aggressiveness=0.5)
    assert dyntraj.race_config(**config) == config
    assert config["strategy"] == "lgm-only" and config["speed"] == 7.0
    assert config["aggressiveness"] == 0.5


def test_sweep_on_a_process_pool_gives_the_same_rows(rows):
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        assert dyntraj.sweep(executor=pool, **GRID) == rows


def test_sweep_on_a_dask_cluster_gives_the_same_rows(rows):
    distributed = pytest.importorskip("distributed")
    # Two single-threaded worker processes on the loopback interface, no dashboard; the context
    # managers shut the cluster down, the timeouts bound every wait.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None, silence_logs=40,
                                  worker_dashboard_address=None) as cluster, \
            distributed.Client(cluster, timeout=60) as client:
        assert dyntraj.sweep(executor=client, **GRID) == rows


SCENARIOS = os.path.join(os.path.dirname(__file__), "..", "..", "sim", "scenarios")


def test_race_on_a_scenario_file_equals_the_cli(cli, tmp_path):
    scenario = os.path.join(SCENARIOS, "split-s.json")
    code, out, err = cli(["race", "--scenario", scenario, "--laps", "1", "--strategy", "full",
                          "--no-plots", "--out", str(tmp_path)])
    assert code == 0, err
    expected = json.loads(out)
    got = dyntraj.race(scenario=scenario, laps=1, strategy="full")
    assert got["scenario"] == expected["scenario"] == "split-s"
    assert got["gates_total"] == expected["gates_total"] == 5
    for key in ("success", "time_elapsed", "max_speed", "worst_gate_offset"):
        assert got[key] == pytest.approx(expected[key], abs=1e-6), key


def test_scenario_sweeps_are_the_same_on_any_executor():
    scenario = os.path.join(SCENARIOS, "slalom.json")
    grid = dict(speeds=[8.0], delays=[0.5], strategies=["full"], seeds=2, laps=1)
    local = dyntraj.sweep(scenario=scenario, **grid)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        pooled = dyntraj.sweep(scenario=scenario, executor=pool, **grid)
    assert [r["scenario"] for r in local] == ["slalom"] * 2
    assert local == pooled


def test_bad_scenarios_raise_value_errors_naming_the_key(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"track": {"gates": [{"position": [1, 2, 3], "width": 2}]}}')
    with pytest.raises(ValueError, match=r"track\.gates\[0\]\.width"):
        dyntraj.race(scenario=str(bad))
    with pytest.raises(ValueError, match="cannot read"):
        dyntraj.race(scenario=str(tmp_path / "missing.json"))
