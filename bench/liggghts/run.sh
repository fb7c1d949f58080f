#!/bin/bash
# LIGGGHTS 3.8 reference throughput measurements for the millsim mills.
#
# Usage:  bench/liggghts/run.sh [STEP ...]        (run from anywhere; default: all)
#   stl          regenerate STL meshes into out/stl/ (make_mill_stl.py, /usr/bin/python3)
#   seed-settle  seed mill: insert 51,920 spheres, settle NSETTLE steps with the mill
#                still (2 MPI ranks, grid SETTLE_GRID), write out/seed/restart.settled
#   seed         seed mill: from that restart, rotate NROT steps; REPEATS times each
#                with 1 and 2 MPI ranks (2-rank grid P2GRID). Measured = LIGGGHTS
#                "Loop time" of the rotating run only.
#   quick        quick slice: whole job (insert, 20,000 settle steps, QNROT rotating
#                steps, 64,750 = 1 revolution), QREPEATS times each with 1 and 2 ranks
#   liner        the same with millsim's 8 STL lifter bars (in.quick_liner, the file of
#                cases/quick/dem_liner.toml): whole job, LNROT rotating steps, QREPEATS
#                times each with NPS ranks; torque on each mesh in $OUT/liner/torque.*
#   summary      parse the logs into out/summary.md (parse_logs.py)
#   all          stl seed-settle seed quick summary
#
# Environment (defaults):  LIGGGHTS=liggghts  NSETTLE=300000  NROT=3000  REPEATS=3
#   QREPEATS=1  QNROT=64750  LNROT=64750  P2GRID="1 1 2"  SETTLE_GRID="1 1 2"  OUT=<this dir>/out
#   NPS="1 2" (rank counts to measure)  TAG="" (suffix added to log names)
#   SEED_RESTART=$OUT/seed/restart.settled
#   IDLE_MAX=0.3 IDLE_WAIT=120: before each run wait up to IDLE_WAIT s for the machine
#   to be nearly idle (< IDLE_MAX busy cores; other users' load skews timings badly)
# Logs: $OUT/seed/log.*, $OUT/quick/log.*, $OUT/liner/log.*  (LIGGGHTS logs + stdout *.out
#   + wall times)
# Requires: Debian package liggghts (3.8.0: `apt-get install -y liggghts`, binary
# /usr/bin/liggghts; it pulls openmpi-bin). Run as root -> --allow-run-as-root.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$HERE"
LIGGGHTS=${LIGGGHTS:-liggghts}
NSETTLE=${NSETTLE:-300000}
NROT=${NROT:-3000}
REPEATS=${REPEATS:-3}
NPS=${NPS:-"1 2"}
TAG=${TAG:-}
QREPEATS=${QREPEATS:-1}
QNROT=${QNROT:-64750}
LNROT=${LNROT:-64750}
P2GRID=${P2GRID:-"1 1 2"}
SETTLE_GRID=${SETTLE_GRID:-"1 1 2"}
OUT=${OUT:-$HERE/out}
IDLE_MAX=${IDLE_MAX:-0.3}
IDLE_WAIT=${IDLE_WAIT:-120}
MPIRUN="mpirun --allow-run-as-root --bind-to core"

grid_vars() { set -- $1; echo "-var px $1 -var py $2 -var pz $3"; }

stat_jiffies() { awk '/^cpu /{print $2+$3+$4+$7+$8, $5+$6}' /proc/stat; }  # busy idle

busy_cores() {  # machine-wide busy cores over a 3 s window (nobody of ours running)
  local a b; a=$(stat_jiffies); sleep 3; b=$(stat_jiffies)
  echo "$a $b $(nproc)" | awk '{b=$3-$1; i=$4-$2; printf "%.2f", $5*b/(b+i)}'
}

wait_idle() {  # wait (up to IDLE_WAIT s) until other tenants use < IDLE_MAX cores
  local t=0 bc
  while :; do
    bc=$(busy_cores)
    if awk -v b="$bc" -v m="$IDLE_MAX" 'BEGIN{exit !(b < m)}' || [ "$t" -ge "$IDLE_WAIT" ]; then
      echo "$bc"; return
    fi
    sleep 7; t=$((t + 10))
  done
}

launch() {  # launch NP GRID LOG OUTFILE args...
  # Appends to OUTFILE: WALL_SECONDS (whole job), CPU_SECONDS (user+sys of all ranks),
  # HOST_BUSY_CORES (whole machine, from /proc/stat, i.e. ours + anybody else's).
  local np=$1 grid=$2 log=$3 outf=$4; shift 4
  local t0 t1 s0 s1 TIMEFORMAT='%3R %3U %3S' idle
  idle=$(wait_idle)
  s0=$(stat_jiffies); t0=$(date +%s.%N)
  { time $MPIRUN -np "$np" "$LIGGGHTS" -echo none -log "$log" $(grid_vars "$grid") "$@" > "$outf" 2>&1 ; } 2> "$outf.time"
  t1=$(date +%s.%N); s1=$(stat_jiffies)
  echo "$t0 $t1" | awk '{printf "WALL_SECONDS %.3f\n", $2-$1}' >> "$outf"
  awk '{printf "CPU_SECONDS %.3f\n", $2+$3}' "$outf.time" >> "$outf"
  echo "$s0 $s1 $(nproc)" | awk '{b=$3-$1; i=$4-$2; printf "HOST_BUSY_CORES %.2f\n", $5*b/(b+i)}' >> "$outf"
  echo "BUSY_CORES_BEFORE $idle" >> "$outf"
  rm -f "$outf.time"
  tail -4 "$outf"
}

do_stl() {
  mkdir -p "$OUT/stl"
  # seed: end plates as 240-sector fans (--dplate 0) - this is the mesh stored in the
  # restart file the reported seed numbers were measured from (a restart's mesh
  # overrides the STL given on reading). slice: ring-triangulated end plates (default).
  /usr/bin/python3 make_mill_stl.py --diameter 0.300 --length 0.335 --out "$OUT/stl" --prefix seed --dplate 0
  /usr/bin/python3 make_mill_stl.py --diameter 0.300 --length 0.05  --out "$OUT/stl" --prefix slice
}

stlvars() { echo "-var stlshell $OUT/stl/$1_shell.stl -var stlends $OUT/stl/$1_ends.stl"; }

do_seed_settle() {
  mkdir -p "$OUT/seed"
  launch 2 "$SETTLE_GRID" "$OUT/seed/log.settle" "$OUT/seed/settle.out" \
    -in in.seed_mill $(stlvars seed) -var nsettle "$NSETTLE" -var nrot 0 -var thermo_every 5000 \
    -var save_restart 1 -var restart_every 50000 -var restart_out "$OUT/seed/restart.settled"
}

do_seed() {
  local rst=${SEED_RESTART:-$OUT/seed/restart.settled}
  [ -f "$rst" ] || { echo "missing $rst: run '$0 seed-settle' first (or set SEED_RESTART)"; exit 1; }
  for r in $(seq 1 "$REPEATS"); do
    for np in $NPS; do
      local grid="1 1 1"; [ "$np" = 2 ] && grid=$P2GRID
      local tag="np${np}.r${r}${TAG}"
      echo "seed rotate $tag grid=($grid)"
      launch "$np" "$grid" "$OUT/seed/log.rot.$tag" "$OUT/seed/rot.$tag.out" \
        -in in.seed_mill $(stlvars seed) -var from_restart 1 -var restart_in "$rst" \
        -var nrot "$NROT" -var thermo_every 1000
    done
  done
}

do_quick() {
  mkdir -p "$OUT/quick"
  for r in $(seq 1 "$QREPEATS"); do
    for np in $NPS; do
      local grid="1 1 1"; [ "$np" = 2 ] && grid=$P2GRID
      local tag="np${np}.r${r}${TAG}"
      echo "quick slice $tag grid=($grid)"
      launch "$np" "$grid" "$OUT/quick/log.job.$tag" "$OUT/quick/job.$tag.out" \
        -in in.quick_slice $(stlvars slice) -var nrot "$QNROT"
    done
  done
}

do_liner() {
  mkdir -p "$OUT/liner"
  for r in $(seq 1 "$QREPEATS"); do
    for np in $NPS; do
      local grid="1 1 1"; [ "$np" = 2 ] && grid=$P2GRID
      local tag="np${np}.r${r}${TAG}"
      echo "quick slice with the STL liner $tag grid=($grid)"
      launch "$np" "$grid" "$OUT/liner/log.job.$tag" "$OUT/liner/job.$tag.out" \
        -in in.quick_liner $(stlvars slice) -var nrot "$LNROT" \
        -var torque_out "$OUT/liner/torque.$tag.txt"
    done
  done
}

do_summary() { /usr/bin/python3 parse_logs.py "$OUT" | tee "$OUT/summary.md"; }

[ $# -eq 0 ] && set -- all
for step in "$@"; do
  case "$step" in
    stl) do_stl ;;
    seed-settle) do_seed_settle ;;
    seed) do_seed ;;
    quick) do_quick ;;
    liner) do_liner ;;
    summary) do_summary ;;
    all) do_stl; do_seed_settle; do_seed; do_quick; do_summary ;;
    *) echo "unknown step $step"; exit 2 ;;
  esac
done
