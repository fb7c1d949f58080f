#!/usr/bin/env bash
# The developed-flow window of the seed mill (docs/performance.md), interFoam and millsim in
# turn, so that both see the same machine: REPS rounds of [interFoam serial, millsim 1 thread,
# interFoam 2 ranks, millsim 2 threads]. Needs the spun-up states that
# bench/interfoam/run_developed.sh and bench/run_fluid_developed.sh leave behind
# (/tmp/interfoam-developed/case at START, BUILD/bench/fluid-developed-SUBSTEPS).
# Usage: bench/interleaved_vof_vs_interfoam.sh [BUILD=build]; env START, WINDOW, REPS, SUBSTEPS.
set -euo pipefail
BUILD=${1:-build}
START=${START:-2.0}; WINDOW=${WINDOW:-0.25}; REPS=${REPS:-3}; SUBSTEPS=${SUBSTEPS:-4}
HERE="$(cd "$(dirname "$0")" && pwd)"
source "$HERE/interfoam/env.sh"
CASE=/tmp/interfoam-developed/case
BASE=$BUILD/bench/fluid-developed-$SUBSTEPS
END=$(python3 -c "print('%.10g' % ($START + $WINDOW))")
[ -d "$CASE" ] && [ -f "$BASE/checkpoint/state.bin" ] || { echo "spin up first (see header)"; exit 2; }
# interFoam continues from its latest time folder (START) to END, whatever the spin-up left.
sed -i "s/^startFrom .*/startFrom       latestTime;/; s/^endTime .*/endTime         $END;/; s/^writeInterval .*/writeInterval   $WINDOW;/" "$CASE/system/controlDict"
interfoam() {  # $1 = 1 or 2 ranks; prints the wall seconds
  (cd "$CASE" && rm -rf "$END" processor* &&
   if [ "$1" = 1 ]; then t0=$(date +%s.%N); interFoam > log.interleaved 2>&1; t1=$(date +%s.%N)
   else decomposePar -force -latestTime > /dev/null 2>&1
        t0=$(date +%s.%N); mpirun --allow-run-as-root -np 2 interFoam -parallel > log.interleaved 2>&1
        t1=$(date +%s.%N); fi
   python3 -c "print('%.1f' % ($t1 - $t0))")
}
millsim() {  # $1 = threads; prints the wall seconds
  local dir=$BUILD/bench/fluid-interleaved
  rm -rf "$dir"; cp -r "$BASE" "$dir"
  local t0 t1; t0=$(date +%s.%N); "$BUILD/millsim" resume "$dir" --threads "$1" --quiet; t1=$(date +%s.%N)
  python3 -c "print('%.1f' % ($t1 - $t0))"
}
echo "round,interfoam_1,millsim_1,ratio_1,interfoam_2,millsim_2,ratio_2"
for r in $(seq "$REPS"); do
  f1=$(interfoam 1); m1=$(millsim 1); f2=$(interfoam 2); m2=$(millsim 2)
  python3 -c "print('$r,$f1,$m1,%.3f,$f2,$m2,%.3f' % ($f1 / $m1, $f2 / $m2))"
done
