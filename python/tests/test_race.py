"""race and sweep: the same rows as `dyntraj race`, and the same rows whatever the executor (C++
threads, a process pool, a Dask cluster of two workers on the loopback interface)."""
import concurrent.futures
import csv
import json
import math
import os

import pytest

import dyntraj

GRID = dict(speeds=[10.0], delays=[0.0, 0.5], strategies=["full", "ideal"], seeds=2, laps=1)
# The keys of the program's summary.json, in its order (sim/output.cpp), then the row's own.
SUMMARY_KEYS = ["speed_limit", "delay", "strategy", "seed", "max_reference_speed",
                "mean_reference_speed", "max_speed", "mean_speed", "time_elapsed", "gates_passed",
                "gates_total", "success", "scenario", "lap_times", "worst_gate_offset", "crashed",
                "heading", "minimize", "aggressiveness", "worst_camera_angle_deg",
                "mean_camera_angle_deg"]
ROW_KEYS = SUMMARY_KEYS + ["modifier", "gate_speed", "perception_noise", "laps", "end_reason",
                           "max_tracking_error", "max_waypoint_miss", "mean_waypoint_miss",
                           "speed_overshoot", "acceleration_overshoot", "modify_calls",
                           "regenerations", "swaps", "modifiers_added", "rejected", "observations",
                           "observations_dropped"]


@pytest.fixture(scope="module")
def rows():
    return dyntraj.sweep(**GRID)


def assert_summary(got, expected):
    """A row against the program's summary.json: every key, in order, to the file's 1e-6."""
    assert list(got)[:len(expected)] == list(expected)
    for key, value in expected.items():
        if isinstance(value, (list, float)):
            assert got[key] == pytest.approx(value, abs=1e-6), key  # printed to 1e-6
        else:
            assert got[key] == value, key


@pytest.mark.parametrize("heading", ["constant", "next-gate"])
def test_race_equals_the_cli(cli, tmp_path, heading):
    code, out, err = cli(["race", "--laps", "1", "--speed", "12", "--delay", "0.3", "--strategy",
                          "full", "--modifier", "bump", "--seed", "3", "--heading", heading,
                          "--no-plots", "--out", str(tmp_path)])
    assert code == 0, err
    expected = json.loads(out)
    assert list(expected) == SUMMARY_KEYS
    got = dyntraj.race(laps=1, speed=12, delay=0.3, strategy="full", modifier="bump", seed=3,
                       heading=heading)
    assert_summary(got, expected)


def test_a_race_row_has_every_summary_key_and_the_heading_option():
    constant = dyntraj.race(laps=1)
    assert list(constant) == ROW_KEYS
    assert constant["heading"] == "constant" and constant["minimize"] == "jerk"
    assert constant["aggressiveness"] == 0.0 and constant["scenario"] == "stadium"
    turned = dyntraj.race(laps=1, heading="next-gate", aggressiveness=0.2)
    assert turned["heading"] == "next-gate" and turned["aggressiveness"] == 0.2
    # The nose follows the gates: the camera looks at them far better than with ψ ≡ 0.
    assert 0.0 < turned["worst_camera_angle_deg"] < constant["worst_camera_angle_deg"]
    assert dyntraj.race_config(heading="velocity")["heading"] == "velocity"
    assert dyntraj.race_config()["heading"] == "constant"


def test_an_ideal_row_reports_no_delay_as_the_summary_does():
    assert dyntraj.race(laps=1, strategy="ideal", delay=0.7)["delay"] == 0.0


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


def test_sweep_grids_headings_gate_speeds_and_noises_in_the_programs_order():
    grid = dict(speeds=[10.0], delays=[0.5], strategies=["full"], seeds=1, laps=1)
    rows = dyntraj.sweep(headings=["constant", "velocity"], gate_speeds=[0.1, 0.5],
                         noises=[0.0, 0.05], **grid)
    assert [(r["heading"], r["gate_speed"], r["perception_noise"]) for r in rows] == [
        (h, g, n) for h in ("constant", "velocity") for g in (0.1, 0.5) for n in (0.0, 0.05)]
    for r in rows:
        assert r == dyntraj.race(speed=10, delay=0.5, strategy="full", seed=1, laps=1,
                                 heading=r["heading"], gate_speed=r["gate_speed"],
                                 perception_noise=r["perception_noise"])
    # None: the one value of the option.
    one = dyntraj.sweep(heading="next-gate", gate_speed=0.5, perception_noise=0.05, **grid)
    assert [(r["heading"], r["gate_speed"], r["perception_noise"]) for r in one] == [("next-gate", 0.5, 0.05)]
    assert one[0] == dyntraj.race(speed=10, delay=0.5, strategy="full", seed=1, laps=1,
                                  heading="next-gate", gate_speed=0.5, perception_noise=0.05)


def test_sweep_grids_equal_the_clis(cli, tmp_path):
    code, out, err = cli(["race", "--sweep", "--headings", "constant,next-gate", "--gate-speeds",
                          "0.1,0.5", "--noises", "0,0.05", "--speeds", "10", "--delays", "0.5",
                          "--strategies", "full", "--seeds", "1", "--laps", "1", "--threads", "2",
                          "--no-plots", "--out", str(tmp_path)])
    assert code == 0, err
    with open(tmp_path / "results.csv", newline="") as f:
        expected = list(csv.DictReader(f))
    rows = dyntraj.sweep(speeds=[10], delays=[0.5], strategies=["full"], seeds=1, laps=1,
                         headings=["constant", "next-gate"], gate_speeds=[0.1, 0.5], noises=[0, 0.05])
    assert len(rows) == len(expected) == 8
    for got, want in zip(rows, expected):
        assert got["heading"] == want["heading"]
        for key in ("gate_speed", "perception_noise", "success", "time_elapsed", "max_speed",
                    "worst_camera_angle_deg"):
            assert got[key] == pytest.approx(float(want[key]), abs=1e-6), key


def test_scenario_sweeps_grid_the_gate_speed_only_when_asked():
    scenario = os.path.join(SCENARIOS, "slalom.json")
    grid = dict(speeds=[8.0], delays=[0.5], strategies=["full"], seeds=1, laps=1)
    own = dyntraj.sweep(scenario=scenario, **grid)
    assert own == [dyntraj.race(scenario=scenario, speed=8, delay=0.5, strategy="full", laps=1)]
    fast = dyntraj.sweep(scenario=scenario, gate_speeds=[1.0], headings=["velocity"], **grid)
    assert fast == [dyntraj.race(scenario=scenario, speed=8, delay=0.5, strategy="full", laps=1,
                                 gate_speed=1.0, heading="velocity")]
    assert fast[0]["gate_speed"] == 1.0 and fast[0]["heading"] == "velocity"


def test_the_perception_model_equals_the_clis(cli, tmp_path):
    options = dict(map_error=0.2, range=25.0, field_of_view=120.0, min_detection_distance=0.5,
                   dropout=0.1, estimator="kalman", perception_noise=0.05)
    code, out, err = cli(["race", "--laps", "1", "--map-error", "0.2", "--range", "25",
                          "--field-of-view", "120", "--min-detection-distance", "0.5", "--dropout",
                          "0.1", "--estimator", "kalman", "--perception-noise", "0.05",
                          "--no-plots", "--out", str(tmp_path)])
    assert code == 0, err
    expected = json.loads(out)
    got = dyntraj.race(laps=1, **options)
    assert_summary(got, expected)
    details = json.loads((tmp_path / "details.json").read_text())["perception"]
    assert got["observations"] == details["observations"] > 0
    assert got["observations_dropped"] == details["observations_dropped"] > 0
    config = dyntraj.race_config(**options)
    assert dyntraj.race_config(**config) == config
    assert dyntraj.race_config()["range"] is None and dyntraj.race_config()["estimator"] == "latest"
    # Everything seen by default; a narrow camera sees less.
    assert dyntraj.race(laps=1, field_of_view=60.0)["observations"] < dyntraj.race(laps=1)["observations"]


def test_bad_perception_options_name_the_field():
    for options, field in ((dict(dropout=1.0), "perception.dropout"),
                           (dict(field_of_view=0.0), "perception.field_of_view"),
                           (dict(map_error=11.0), "perception.map_error"),
                           (dict(range=5.0, min_detection_distance=6.0), "perception.min_distance"),
                           (dict(estimator="median"), "estimator")):
        with pytest.raises(ValueError, match=field.replace(".", r"\.")):
            dyntraj.race_config(**options)
    with pytest.raises(TypeError):
        dyntraj.race_config(estimator=1)
