#!/usr/bin/env bash
# The quick slice's bench job (the millsim side of bench/dem_side_by_side.sh) on 1 and 2
# threads, for one or more millsim binaries in turn, ROUNDS times; prints each run and, per
# binary, the medians and the two-thread speed-up of the medians. Two-thread times on a shared
# virtual machine vary by tens of percent from minute to minute: compare binaries only within
# one run of this script.
#   bench/dem_two_threads.sh ROUNDS BIN [BIN...]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PY=/usr/bin/python3
ROUNDS=${1:?usage: dem_two_threads.sh ROUNDS BIN [BIN...]}
shift
[ $# -ge 1 ] || { echo "usage: dem_two_threads.sh ROUNDS BIN [BIN...]" >&2; exit 2; }
LOG=$(mktemp)
trap 'rm -f "$LOG"' EXIT
for r in $(seq "$ROUNDS"); do
  for b in "$@"; do
    for t in 1 2; do
      w=$(mktemp -d)
      "$b" run "$ROOT/cases/quick/dem.toml" --out "$w/q" --threads "$t" --quiet \
        --set time.end=1.695 --set average.start=0.4 --set time.dem_step=2e-5 \
        --set output.vtk=false --set output.plots=false --set output.checkpoint_every=0 > /dev/null
      line=$($PY -c "import json,sys; d=json.load(open(sys.argv[1])); print(round(d['wall_time_s'], 2))" "$w/q/summary.json")
      echo "$r $b $t $line" | tee -a "$LOG"
      rm -rf "$w"
    done
  done
done
$PY - "$LOG" <<'PYEOF'
import collections, statistics, sys
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    _, b, t, s = line.split()
    runs[(b, t)].append(float(s))
for b in dict.fromkeys(k[0] for k in runs):
    one, two = statistics.median(runs[(b, "1")]), statistics.median(runs[(b, "2")])
    print(f"{b}: 1 thread {one:.2f} s, 2 threads {two:.2f} s (min {min(runs[(b, '2')]):.2f}), "
          f"speed-up {one / two:.2f}x (medians)")
PYEOF
