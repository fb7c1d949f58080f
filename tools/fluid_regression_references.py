#!/usr/bin/python3
"""Regression references of the fluid and the coupled models
(tests/regression/test_fluid_references.cpp).

Each configuration below is a shortened form of a shipped quick case. A reference is the mean
of each physical figure over a set of runs that differ only in what the physics does not
depend on, and its tolerance comes from their spread:

- pure VOF (deterministic): the grid spread. The configuration is run at cell sizes
  h0 (1 + delta) for the deltas in GRID_DELTAS (h0 itself excluded); the test runs h0. The
  spread samples the discretisation error (the wall's cut cells and the interface fall
  differently on each grid), which is what a change of scheme of the same order moves.
- one-way and two-way: the run-to-run spread over insertion seeds (SEEDS); the test runs seed
  1, which is not among them. A faster kernel that sums in another order gives another
  trajectory of the charge, so these references compare physics, not bits.

tolerance = max(TOLERANCE_SIGMAS x sample standard deviation, floor) for the grid spread; for
the seeds, as tools/dem_regression_references.py: max(t s sqrt(1 + 1/n), floor), the half-width
of the prediction interval of one more run, with Student's t at a two-sided level of
FAMILY_ALPHA over the configuration's figures (an unchanged solver fails a configuration with a
probability below 1 %). The floor is the resolution of the figure. (4 s from six seeds let
the unchanged solver fail: the one-way surface at x = 0 moved 5.5 of those s with a mere change
of the charge's summation order.) The figures: torque (the drive's, and the fluid's share in the
coupled models), the slurry's centre of mass, the averaged free surface's height at
SURFACE_X, and in the two-way model the charge's shoulder and toe angles and loading.

Usage: tools/fluid_regression_references.py BUILD/millsim [--jobs 2] [--only NAME]
       [--set KEY=VALUE ...] [--json OUT]
Writes tests/data/fluid_regression_references.json unless --json says otherwise; with --set
(a deliberate physics change) it runs the test's own run (h0, seed 1) with the change, prints
how many tolerances each figure moves, and writes nothing.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from dem_regression_references import FAMILY_ALPHA, student_t_quantile  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Cell sizes of the grid spread, relative to the test's h0 (pure VOF).
GRID_DELTAS = [-0.12, -0.09, -0.06, -0.03, 0.03, 0.06, 0.09, 0.12]
SEEDS = list(range(2, 14))  # 12 seeds: 6 underestimated the spread (commit message)
TEST_SEED = 1
TOLERANCE_SIGMAS = 4.0
# Heights of the averaged free surface (alpha = 0.5 on the transverse map) at these x (m).
SURFACE_X = [-0.06, -0.03, 0.0, 0.03, 0.06]

# The quick slice (cases/quick/*.toml), shortened. Coupled: a 25 mm slice with the study's
# balls (4,150 = 51,920 x 0.02 / 0.25), settling 0.2 s into the slurry, then 0.3 s of turning
# averaged over its last 0.2 s.
COUPLED = ["fluid.cell_size=0.00625", "mill.length=0.025", "particles.fill.length=0.02",
           "particles.count=4150", "time.settle=0.2", "time.end=0.5", "average.start=0.3"]
# name -> (case file, overrides, kind, h0 for the VOF ones)
CONFIGS = {
    # Laminar pure VOF: 1.2 s from rest (the mill turns from 0.05 s), averaged over 0.6-1.2 s on
    # a map of fixed 5 mm cells (by default the map's cells follow the fluid's).
    "quick_vof": ("cases/quick/vof.toml", ["time.settle=0.05", "time.end=1.2", "average.start=0.6",
                                           "average.cell_size=0.005"], "grid", 0.0075),
    # The same with the study's realizable k-epsilon.
    "quick_vof_k_epsilon": ("cases/quick/vof.toml",
                            ["fluid.turbulence=realizable_k_epsilon", "time.settle=0.05",
                             "time.end=1.2", "average.start=0.6", "average.cell_size=0.005"],
                            "grid", 0.0075),
    "quick_one_way": ("cases/quick/one_way.toml", COUPLED, "seeds", None),
    "quick_two_way": ("cases/quick/two_way.toml", COUPLED, "seeds", None),
}
COMMON = ["output.vtk=false", "output.plots=false", "output.checkpoint_every=0"]

FLOORS = {
    "shoulder_angle_deg": 1.0,  # the shell profile's bins are 2 degrees wide
    "toe_angle_deg": 1.0,
    "slurry_com_x_m": 0.1e-3,   # a fiftieth of the averaging map's 5 mm cells
    "slurry_com_y_m": 0.1e-3,
}
for _x in SURFACE_X:
    FLOORS[f"surface_y_at_{_x:+.2f}_m"] = 0.1e-3


def surface_height(path, x):
    """y of the averaged free surface at x, linear between the map's columns."""
    points = []
    with open(path) as f:
        next(f)
        for line in f:
            px, py = (float(v) for v in line.split(","))
            points.append((px, py))
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x0 <= x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    raise RuntimeError(f"{path}: the free surface does not reach x = {x}")


def figures_of(out, kind_name):
    with open(out + "/summary.json") as f:
        s = json.load(f)
    fig = {"torque_Nm": s["torque_Nm"],
           "slurry_com_x_m": s["slurry_centre_of_mass_m"][0],
           "slurry_com_y_m": s["slurry_centre_of_mass_m"][1]}
    if kind_name != "quick_vof" and kind_name != "quick_vof_k_epsilon":
        fig["torque_fluid_Nm"] = s["torque_fluid_Nm"]
    if kind_name == "quick_two_way":
        fig["shoulder_angle_deg"] = s["shoulder_angle_deg"]
        fig["toe_angle_deg"] = s["toe_angle_deg"]
        fig["mill_loading"] = s["mill_loading"]
    for x in SURFACE_X:
        fig[f"surface_y_at_{x:+.2f}_m"] = surface_height(out + "/profiles/free_surface.csv", x)
    fig["_wall_s"] = s["wall_time_s"]
    return fig


def run(binary, name, variant, extra):
    """variant: a cell size (grid) or an insertion seed (seeds)."""
    case, overrides, kind, _ = CONFIGS[name]
    with tempfile.TemporaryDirectory() as tmp:
        args = [binary, "run", os.path.join(ROOT, case), "--out", tmp + "/out", "--force",
                "--threads", "1", "--quiet"]
        own = [f"fluid.cell_size={variant:.6g}"] if kind == "grid" else [f"particles.seed={variant}"]
        for s in overrides + COMMON + own + extra:
            args += ["--set", s]
        subprocess.run(args, check=True)
        return figures_of(tmp + "/out", name)


def variants(name):
    _, _, kind, h0 = CONFIGS[name]
    if kind == "grid":
        return [h0 * (1.0 + d) for d in GRID_DELTAS]
    return SEEDS


def test_variant(name):
    _, _, kind, h0 = CONFIGS[name]
    return h0 if kind == "grid" else TEST_SEED


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", action="append")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json",
                    default=os.path.join(ROOT, "tests/data/fluid_regression_references.json"))
    a = ap.parse_args()
    names = a.only or list(CONFIGS)

    if a.set:  # a deliberate change: how far does it move the test's own run?
        ref = json.load(open(a.json))
        with ThreadPoolExecutor(a.jobs) as pool:
            results = list(pool.map(lambda n: run(a.binary, n, test_variant(n), a.set), names))
        for n, r in zip(names, results):
            print(f"{n} with {' '.join(a.set)}:")
            worst = 0.0
            for key, entry in ref[n]["figures"].items():
                moved = (r[key] - entry["mean"]) / entry["tolerance"]
                worst = max(worst, abs(moved))
                print(f"  {key:26s} {r[key]:12.5g}  ref {entry['mean']:12.5g}  "
                      f"moved {moved:+.2f} tolerances")
            print(f"  -> {'FAILS' if worst > 1.0 else 'passes'} (largest {worst:.2f})")
        return 0

    jobs = [(n, v) for n in names for v in variants(n)]
    with ThreadPoolExecutor(a.jobs) as pool:
        results = list(pool.map(lambda job: run(a.binary, job[0], job[1], []), jobs))
    by_name = {n: [r for (m, _), r in zip(jobs, results) if m == n] for n in names}

    out = json.load(open(a.json)) if os.path.exists(a.json) else {}
    out["_about"] = (
        "Written by tools/fluid_regression_references.py: mean and sample standard deviation "
        f"over cell sizes h0 (1 + delta), delta in {GRID_DELTAS} (pure VOF), or over insertion "
        f"seeds {SEEDS} (coupled), one thread each; tolerance = max({TOLERANCE_SIGMAS} sigma, "
        "floor) for the grids, max(t sigma sqrt(1 + 1/n), floor) for the seeds, t Student's at "
        f"a two-sided level of {FAMILY_ALPHA} / (figures of the configuration). "
        "tests/regression/test_fluid_references.cpp runs h0, or seed "
        f"{TEST_SEED}.")
    for n in names:
        runs = by_name[n]
        case, overrides, kind, h0 = CONFIGS[n]
        figures = {}
        keys = [k for k in runs[0] if not k.startswith("_")]
        count = len(runs)
        t = student_t_quantile(1 - FAMILY_ALPHA / len(keys) / 2, count - 1)
        for key in keys:
            vals = [r[key] for r in runs]
            sd = statistics.stdev(vals)
            spread = (TOLERANCE_SIGMAS * sd if kind == "grid"
                      else t * sd * math.sqrt(1 + 1 / count))
            figures[key] = {"mean": statistics.mean(vals), "sigma": sd,
                            "tolerance": max(spread, FLOORS.get(key, 0.0)), "runs": vals}
        entry = {"case": case, "overrides": overrides + COMMON, "spread": kind,
                 "wall_s_per_run": statistics.median(r["_wall_s"] for r in runs),
                 "figures": figures}
        if kind == "grid":
            entry["cell_size"] = h0
            entry["spread_cell_sizes"] = variants(n)
        else:
            entry["seed"] = TEST_SEED
            entry["spread_seeds"] = SEEDS
            entry["t_factor"] = t
        out[n] = entry
        print(f"{n}: {len(runs)} runs, median wall {entry['wall_s_per_run']:.1f} s")
        for key, e in figures.items():
            print(f"  {key:26s} {e['mean']:12.5g} +- {e['sigma']:10.3g}  "
                  f"(tolerance {e['tolerance']:.3g})")
    with open(a.json, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
