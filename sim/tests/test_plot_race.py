#!/usr/bin/env python3
"""The race plots (sim/plot_race.py) on real `dyntraj race` outputs: a one-lap stadium race, a
one-lap split-s (tilted gates), a one-lap race through a face-up gate and a tiny sweep. The figures
are built without saving and inspected: legends, colour bar, gate outlines, limit lines, seeds.

    test_plot_race.py DYNTRAJ [unittest options]

Exit code 77 (ctest: skipped) when matplotlib is missing.
"""
import csv
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

try:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.container import ErrorbarContainer
    from matplotlib.patches import Polygon
except ImportError:
    print("matplotlib is missing: skipped", file=sys.stderr)
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
SIM = os.path.dirname(HERE)
SCRIPT = os.path.join(SIM, "plot_race.py")
DYNTRAJ = None  # set from the command line

spec = importlib.util.spec_from_file_location("plot_race", SCRIPT)
plot_race = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot_race)

# A climb through a gate facing straight up, between two upright gates.
FACE_UP = {
    "name": "face-up",
    "track": {
        "start": {"position": [0, 0, 1.5]},
        "laps": 1,
        "gates": [
            {"position": [6, 0, 1.5], "normal": [1, 0, 0], "size": 1.5},
            {"position": [10, 0, 4], "normal": [0, 0, 1], "size": 1.5},
            {"position": [14, 0, 6.5], "normal": [1, 0, 0], "size": 1.5},
        ],
    },
    "limits": {"velocity": 5, "acceleration": 15},
}


def race(out, *args, plots=False):
    env = dict(os.environ, DYNTRAJ_RACE_PLOT_SCRIPT=SCRIPT, MPLBACKEND="Agg")
    command = [DYNTRAJ, "race", "--out", out] + list(args) + ([] if plots else ["--no-plots"])
    p = subprocess.run(command, capture_output=True, text=True, timeout=240, env=env)
    if p.returncode != 0:
        raise AssertionError(f"{' '.join(command)} failed: {p.stderr}")
    return p


def drawn(fig):
    """Lays the figure out as saving it would (axes locators, fixed aspects) and returns it."""
    fig.draw_without_rendering()
    return fig


def legend_texts(ax):
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend is not None else []


def figure_legend_texts(fig):
    return [t for ax in fig.axes for t in legend_texts(ax)] + \
        [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def axes_with_ylabel(fig, text):
    return [a for a in fig.axes if text in a.get_ylabel()]


def gate_patches(ax):
    return [p for p in ax.patches if isinstance(p, Polygon) and p.get_gid() == "gate"]


def extent(points):
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    return max(xs) - min(xs), max(ys) - min(ys)


class PlotRace(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="plot_race_test_")
        cls.stadium = os.path.join(cls.tmp, "stadium")
        race(cls.stadium, "--laps", "1", plots=True)
        cls.split_s = os.path.join(cls.tmp, "split-s")
        race(cls.split_s, "--scenario", os.path.join(SIM, "scenarios", "split-s.json"), "--laps",
             "1")
        scenario = os.path.join(cls.tmp, "face-up.json")
        with open(scenario, "w") as f:
            json.dump(FACE_UP, f)
        cls.face_up = os.path.join(cls.tmp, "face-up")
        race(cls.face_up, "--scenario", scenario)
        cls.sweep = os.path.join(cls.tmp, "sweep")
        race(cls.sweep, "--sweep", "--laps", "1", "--speeds", "5,10", "--delays", "0,0.5",
             "--seeds", "2", plots=True)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_race_writes_every_png(self):
        for name in ("track_top_view.png", "track_side_view.png", "references.png"):
            self.assertTrue(os.path.getsize(os.path.join(self.stadium, name)) > 0, name)
        for name, _ in plot_race.sweep_figures(self.sweep):
            self.assertTrue(os.path.getsize(os.path.join(self.sweep, name)) > 0, name)

    def test_top_view_legend_names_the_vehicle_and_the_missed_gate(self):
        fig = plot_race.top_view_figure(plot_race.load_run(self.stadium))
        texts = legend_texts(fig.axes[0])
        self.assertTrue(any(t.startswith("vehicle") for t in texts), texts)
        self.assertTrue(any(t.startswith("reference") for t in texts), texts)
        self.assertTrue(any(t.startswith("missed gate") for t in texts), texts)

    def test_top_view_counts_and_marks_a_missed_gate(self):
        folder = os.path.join(self.tmp, "stadium-miss")
        shutil.copytree(self.stadium, folder, dirs_exist_ok=True)
        path = os.path.join(folder, "gates.csv")
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        rows[2]["result"] = "miss"
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        fig = plot_race.top_view_figure(plot_race.load_run(folder))
        ax = fig.axes[0]
        texts = legend_texts(ax)
        self.assertTrue(any(t.startswith("missed gate (1;") for t in texts), texts)
        red_crosses = [line for line in ax.lines
                       if line.get_marker() == "X" and line.get_color() == "red"]
        self.assertEqual(len(red_crosses), 1)

    def check_colour_bar_height(self, fig):
        drawn(fig)
        bars = axes_with_ylabel(fig, "speed [m/s]")
        self.assertEqual(len(bars), 1, [a.get_ylabel() for a in fig.axes])
        main = fig.axes[0]
        height = main.get_window_extent().height
        self.assertAlmostEqual(bars[0].get_window_extent().height / height, 1.0, delta=0.02)
        self.assertAlmostEqual(bars[0].get_window_extent().y0, main.get_window_extent().y0,
                               delta=0.02 * height)

    def test_colour_bars_are_as_tall_as_their_axes(self):
        run = plot_race.load_run(self.stadium)
        self.check_colour_bar_height(plot_race.top_view_figure(run))
        self.check_colour_bar_height(plot_race.side_view_figure(run))
        self.check_colour_bar_height(plot_race.top_view_figure(plot_race.load_run(self.split_s)))

    def test_side_view_upright_gates_are_vertical_and_labelled(self):
        run = plot_race.load_run(self.stadium)
        ax = plot_race.side_view_figure(run).axes[0]
        gates = gate_patches(ax)
        crossed = [r for r in run["gates"] if r["result"] in ("pass", "miss")]
        self.assertEqual(len(gates), len(crossed))
        for patch in gates:
            width, height = extent(patch.get_xy())
            self.assertLess(width, 1e-6)
            self.assertAlmostEqual(height, 1.5, places=6)
        labels = {t.get_text() for t in ax.texts}
        self.assertTrue({f"G{r['gate']}" for r in crossed} <= labels, labels)

    def test_side_view_draws_tilted_gates_slanted(self):
        run = plot_race.load_run(self.split_s)
        gates = gate_patches(plot_race.side_view_figure(run).axes[0])
        self.assertTrue(gates)
        widths = [extent(p.get_xy())[0] for p in gates]
        # Split-s gate 1's normal, from gate 0 to gate 2, points 2 m down over 10.8 m.
        self.assertGreater(max(widths), 0.2, widths)

    def test_side_view_draws_a_face_up_gate_flat(self):
        run = plot_race.load_run(self.face_up)
        outlines = {o["gate"]: o for o in plot_race.gate_outlines(run)}
        self.assertIn(1, outlines, run["gates"])
        width, height = extent(outlines[1]["corners"])
        self.assertLess(height, 1e-6)
        self.assertAlmostEqual(width, 1.5, delta=0.05)
        # At the gate's height, where the vehicle crossed its plane.
        self.assertAlmostEqual(outlines[1]["corners"][0][1], 4.0, delta=0.05)
        for g in (0, 2):
            self.assertLess(extent(outlines[g]["corners"])[0], 1e-6)

    def test_references_show_speed_and_acceleration_against_their_limits(self):
        run = plot_race.load_run(self.stadium)
        fig = plot_race.references_figure(run)
        limits = {"‖v‖": float(run["summary"]["speed_limit"]),
                  "‖a‖": float(run["details"]["acceleration_limit"])}
        for name, limit in limits.items():
            axes = axes_with_ylabel(fig, name)
            self.assertEqual(len(axes), 1, name)
            lines = [line for line in axes[0].lines if line.get_gid() == "limit"]
            self.assertEqual(len(lines), 1, name)
            self.assertEqual(list(lines[0].get_ydata()), [limit, limit])
            texts = figure_legend_texts(fig)
            self.assertIn("reference", texts)
            self.assertIn("vehicle", texts)
            self.assertIn(f"swap ({len(run['swaps'])})", texts)
            self.assertTrue(any(t.startswith("modifier (") for t in texts), texts)
            handles = {line.get_label(): line for line in axes[0].lines}
            reference, vehicle = handles["reference"], handles["vehicle"]
            self.assertNotEqual(reference.get_color(), vehicle.get_color())
            self.assertNotEqual(reference.get_linestyle(), vehicle.get_linestyle())

    def test_sweep_plots_show_seeds_and_spread_for_every_strategy(self):
        figures = dict(plot_race.sweep_figures(self.sweep))
        self.assertIn("success_vs_delay_bump.png", figures)
        for name, fig in figures.items():
            self.assertIn("2 seeds", fig._suptitle.get_text(), name)
            for ax in fig.axes:
                bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
                self.assertTrue(bars, name)
                strategies = [c.get_label() for c in bars]
                self.assertEqual(strategies, ["full", "regen-only", "lgm-only"], name)
                markers = {c.lines[0].get_marker() for c in bars}
                self.assertEqual(len(markers), 3, name)
                # Side by side: no two strategies at the same delay.
                xs = [x for c in bars for x in c.lines[0].get_xdata()]
                self.assertEqual(len(xs), len(set(xs)), name)
                # The ideal run: its mean and a min–max band.
                self.assertTrue([p for p in ax.patches if p.get_gid() == "spread"], name)
            self.assertIn("min–max", fig.axes[0].get_ylabel(), name)
            self.assertTrue(any(t.startswith("ideal") for t in legend_texts(fig.axes[-1])), name)

def main():
    global DYNTRAJ
    if len(sys.argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    DYNTRAJ = os.path.abspath(sys.argv[1])
    program = unittest.main(argv=[sys.argv[0]] + sys.argv[2:], exit=False, verbosity=2)
    return 0 if program.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
