#!/usr/bin/env bash
# The seed case's settled charge in LIGGGHTS 3.8 and in millsim, in turn in one run, so that
# their ratio is measured on the same machine in the same minutes (issue 12's 5x target).
#   Both start from the same charge: millsim settles cases/seed/dem.toml once (0.25 s at
#   dt 1e-6 s with the mill at rest, VTK on; cached in BUILD/bench/seed-side-state) and
#   bench/liggghts/vtp_to_data.py turns its particle file into a LIGGGHTS data file
#   (positions, velocities, spins). LIGGGHTS cannot take that bed as it is: its shell is a
#   polygon of 240 facets, whose sides lie up to 13 um inside the analytic circle, a thousand
#   times the balls' static overlap (about 1e-8 m), and its tangential springs start at zero;
#   the bed jumps apart (124,324 contacts to 7,254 within 4,000 steps) and settles again. So
#   LIGGGHTS first settles the charge in its own walls, RELAX steps with the mill at rest on
#   2 ranks (cached as a restart file), until it has about millsim's contacts.
#   Then each round runs STEPS steps of the mill turning from rest: LIGGGHTS (in.seed_mill
#   from that restart, 1 rank), millsim (resume a copy of its checkpoint, 1 thread), and the
#   same on 2 ranks / 2 threads. Measured: LIGGGHTS' "Loop time" of the run, millsim's
#   particle_steps_per_s (its time loop).
# Usage: bench/seed_side_by_side.sh [BUILD]; env REPS (3), STEPS (2000), NPS ("1 2"),
# RELAX (40000).
# Requires the Debian packages liggghts and openmpi-bin. Prints a Markdown table (also
# BUILD/bench/seed_side_by_side.md).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "${1:-build}" && pwd)
REPS=${REPS:-3}
STEPS=${STEPS:-2000}
RELAX=${RELAX:-40000}
NPS=${NPS:-"1 2"}
PY=/usr/bin/python3
BIN=$BUILD/millsim
OUT=$BUILD/bench/seed_side_by_side
STATE=$BUILD/bench/seed-side-state
mkdir -p "$OUT"
command -v liggghts > /dev/null || { echo "bench: the Debian package liggghts is needed" >&2; exit 1; }
field() { $PY -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

if [ ! -f "$STATE/checkpoint/state.bin" ]; then
  echo "bench: settling the seed case once (0.25 s at dt 1e-6 s; this takes a while)" >&2
  rm -rf "$STATE"
  "$BIN" run "$ROOT/cases/seed/dem.toml" --out "$STATE" --quiet --set time.settle=0.25 \
    --set time.end=0.3 --set average.start=0.25 --set output.every=0.25 --set output.vtk=true \
    --set output.plots=false --set output.checkpoint_every=0.05 --stop-at 0.25 || true
fi
t0=$(field "$STATE/summary.json" simulated_time_s)
vtp=$(ls "$STATE"/vtk/particles_*.vtp | tail -1)
n=$(field "$STATE/summary.json" particles)
$PY "$ROOT/bench/liggghts/vtp_to_data.py" "$vtp" "$OUT/seed.data" --diameter 0.300 \
  --length 0.335 --density 2200 > /dev/null
OUT="$OUT/liggghts" bash "$ROOT/bench/liggghts/run.sh" stl > /dev/null
stop=$($PY -c "print($t0 + $STEPS * 1e-6)")
stl="-var stlshell $OUT/liggghts/stl/seed_shell.stl -var stlends $OUT/liggghts/stl/seed_ends.stl"
restart=$OUT/restart.relaxed-$RELAX
if [ ! -f "$restart" ]; then
  echo "bench: LIGGGHTS settles the charge in its own walls ($RELAX steps, 2 ranks)" >&2
  (cd "$ROOT/bench/liggghts" && mpirun --allow-run-as-root -np 2 liggghts -echo none \
    -in in.seed_mill -log "$OUT/log.relax" -var from_data 1 -var data_in "$OUT/seed.data" \
    -var nsettle "$RELAX" -var nrot 0 -var thermo_every 5000 -var save_restart 1 \
    -var restart_out "$restart" -var px 1 -var py 1 -var pz 2 $stl > "$OUT/log.relax.out" 2>&1)
fi

liggghts_rate() {  # ranks -> particle-steps/s of LIGGGHTS' run loop
  local log=$OUT/log.np$1 grid="1 1 1"
  [ "$1" = 2 ] && grid="1 1 2"
  set -- "$1" $grid
  (cd "$ROOT/bench/liggghts" && mpirun --allow-run-as-root --bind-to core -np "$1" liggghts -echo none \
    -in in.seed_mill -log "$log" -var from_restart 1 -var restart_in "$restart" \
    -var nrot "$STEPS" -var thermo_every 1000 -var px "$2" -var py "$3" -var pz "$4" $stl \
    > "$log.out" 2>&1)
  awk -v n="$n" -v s="$STEPS" '/^Loop time of/{t=$4} END{printf "%.4g\n", n * s / t}' "$log"
}
millsim_rate() {  # threads -> particle-steps/s of millsim's time loop
  local work
  work=$(mktemp -d)
  cp -r "$STATE/." "$work/"
  "$BIN" resume "$work" --threads "$1" --stop-at "$stop" --quiet 2> /dev/null || true
  field "$work/summary.json" particle_steps_per_s
  rm -rf "$work"
}

declare -A lig mil
for rep in $(seq "$REPS"); do
  for np in $NPS; do
    l=$(liggghts_rate "$np"); m=$(millsim_rate "$np")
    lig[$np]="${lig[$np]:-} $l"; mil[$np]="${mil[$np]:-} $m"
    echo "bench: round $rep, $np core(s): LIGGGHTS $l, millsim $m particle-steps/s" >&2
  done
done

# Touching pairs per ball at the start: LIGGGHTS' contact/atom sum counts each pair twice.
lig_pairs=$(awk -v n="$n" '/^ +Step /{getline; printf "%.3f", $4 / 2 / n; exit}' "$OUT/log.np1")
mil_pairs=$(field "$STATE/summary.json" contacts_per_particle)
args=()
for np in $NPS; do args+=("$np" "${lig[$np]}" "${mil[$np]}"); done
$PY - "$n" "$STEPS" "$lig_pairs" "$mil_pairs" "${args[@]}" <<'EOF' | tee "$BUILD/bench/seed_side_by_side.md"
import statistics, sys
n, steps, lp, mp, rest = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5:]
print(f"Seed case, settled charge ({n:,} balls), {steps} steps of the mill turning from rest, "
      f"dt 1e-6 s; touching pairs per ball at the start: LIGGGHTS {lp:.2f}, millsim {mp:.2f}\n")
print("| cores | LIGGGHTS 3.8, M particle-steps/s (median; runs) | millsim (median; runs) | millsim / LIGGGHTS |")
print("| --- | --- | --- | --- |")
for k in range(0, len(rest), 3):
    lig = [float(x) / 1e6 for x in rest[k + 1].split()]
    mil = [float(x) / 1e6 for x in rest[k + 2].split()]
    L, M = statistics.median(lig), statistics.median(mil)
    runs = lambda v: ", ".join(f"{x:.2f}" for x in v)
    print(f"| {rest[k]} | {L:.2f} ({runs(lig)}) | {M:.2f} ({runs(mil)}) | **{M / L:.2f}** |")
EOF
