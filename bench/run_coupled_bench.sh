#!/usr/bin/env bash
# make bench-coupled: the time split of a two-way coupled step on the study's seed case
# (51,920 balls, 150,000 fluid cells, realizable k-epsilon, one fluid step of 1e-4 s per 100
# DEM steps of 1e-6 s), and the wall time of the full case (6.5 s of rotation after 0.5 s of
# settling) projected from it. Runs COUPLED_TIME simulated seconds from the start on THREADS
# threads (REPS runs, the median), reports the split from summary.json's timing table and
# writes BUILD/bench/coupled_results.md.
#
# The balls are still falling in the first 10 ms, with fewer contacts than in the turning
# mill, so the DEM part of the projection uses DEM_RATE particle-steps/s: the settled seed
# charge's rate from `make bench` (docs/performance.md). The fluid and the coupling stages
# are projected per fluid step as measured.
set -euo pipefail
BUILD=${1:-build}
REPS=${REPS:-1}
THREADS=${THREADS:-2}
COUPLED_TIME=${COUPLED_TIME:-0.01}
DEM_RATE=${DEM_RATE:-53.6e6}
BIN=$BUILD/millsim
PY=/usr/bin/python3
mkdir -p "$BUILD/bench"
out=$BUILD/bench/coupled_results.md
dirs=()
for rep in $(seq "$REPS"); do
  dir=$BUILD/bench/coupled-$THREADS-$rep
  "$BIN" run cases/seed/two_way.toml --out "$dir" --force --threads "$THREADS" --quiet \
    --set time.settle="$($PY -c "print($COUPLED_TIME / 2)")" --set time.end="$COUPLED_TIME" \
    --set average.start=0.0 --set output.vtk=false --set output.plots=false \
    --set output.checkpoint_every=0
  dirs+=("$dir/summary.json")
done
$PY - "$DEM_RATE" "${dirs[@]}" > "$out" <<'PYEOF'
import json, statistics, sys
dem_rate = float(sys.argv[1])
runs = [json.load(open(p)) for p in sys.argv[2:]]
# The run with the median wall time.
runs.sort(key=lambda s: s["wall_time_s"])
s = runs[len(runs) // 2]
t = s["timing_s"]
dem = sum(v for k, v in t.items() if k.startswith("dem."))
stages = {"DEM": dem, "deposition": t.get("deposition", 0.0),
          "interpolation": t.get("interpolation", 0.0), "fluid": t.get("fluid", 0.0)}
other = s["wall_time_s"] - sum(stages.values())
total = s["wall_time_s"]
print("Seed two-way, %d balls, %d fluid cells, %d threads, %.3g s simulated (%d DEM steps, %d "
      "fluid steps), wall %.1f s (median of %d)\n" % (s["particles"], s["fluid_cells"],
      s["threads"], s["simulated_time_s"], s["dem_steps"], s["fluid_steps"], total, len(runs)))
print("| stage | s | share |")
print("| --- | --- | --- |")
for k, v in list(stages.items()) + [("other (analysis, output, set-up of steps)", other)]:
    print("| %s | %.1f | %.1f %% |" % (k, v, 100 * v / total))
print("\nFluid stages per fluid step: " + ", ".join(
    "%s %.3f s" % (k[6:], v / s["fluid_steps"]) for k, v in sorted(t.items()) if k.startswith("fluid_")))
# Projection of the full case: 7.0 s = 7e6 DEM steps and 7e4 fluid steps.
dem_steps, fluid_steps = 7.0 / s["dem_dt_s"], 7.0 / s["fluid_dt_s"]
per_fluid = (stages["deposition"] + stages["interpolation"] + stages["fluid"]) / s["fluid_steps"]
dem_full = dem_steps * s["particles"] / dem_rate
coupled_full = fluid_steps * per_fluid
print("\nProjected full seed case (7 s): DEM %.1f h at %.3g particle-steps/s + fluid and coupling "
      "%.1f h (%.3f s per fluid step x %d) = %.1f h" % (dem_full / 3600, dem_rate,
      coupled_full / 3600, per_fluid, fluid_steps, (dem_full + coupled_full) / 3600))
print("Deposition + interpolation in the projected full case: %.1f %% of the wall time" % (
    100 * fluid_steps * (stages["deposition"] + stages["interpolation"]) / s["fluid_steps"] /
    (dem_full + coupled_full)))
PYEOF
cat "$out"
