#!/bin/bash
# A run whose averaging window is split in halves, to show that the window is long enough
# (tools/window_halves.py; docs/study.md, "Is the averaging window long enough?").
#
# Usage: tools/run_with_window_halves.sh CASE OUT [THREADS] [--set key.path=value ...]
#                                        [--model LABEL=RUN_DIR ...]
#
#   OUT/run/          the run (millsim run CASE --out OUT/run ...), stopped at the middle of its
#                     averaging window [average.start, time.end] with --stop-at, then resumed
#   OUT/first-half/   a copy of OUT/run taken at that stop (no checkpoint, no VTK)
#   OUT/second-half/  the second half, derived exactly by window_halves.py
#   OUT/window_halves.md, OUT/window_halves.png   its report and figure
#
# Resumable: the same command again goes on from where it stopped (a SIGTERM, a --stop-at of
# the batch queue, a crash after a periodic checkpoint): it resumes OUT/run from its checkpoint,
# takes the copy if the run stands at the middle, and never restarts or overwrites a run that
# has passed the middle or finished. A run that never wrote a checkpoint is started again.
# --model runs (other models on the same grid) are passed to window_halves.py for the table of
# model-to-model differences.
#
# Environment: MILLSIM (default: build/millsim of this repository), PY (default /usr/bin/python3).
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
MILLSIM=${MILLSIM:-$HERE/../build/millsim}
PY=${PY:-/usr/bin/python3}
PROG=run_with_window_halves.sh

die() { echo "$PROG: error: $*" >&2; exit 2; }

[ $# -ge 2 ] || die "usage: $PROG CASE OUT [THREADS] [--set key.path=value ...] [--model LABEL=RUN_DIR ...]"
CASE=$1; OUT=$2; shift 2
THREADS=0
if [ $# -gt 0 ] && [[ $1 != --* ]]; then THREADS=$1; shift; fi
[[ $THREADS =~ ^[0-9]+$ ]] || die "THREADS = '$THREADS': expected a whole number"
SETS=(); MODELS=()
while [ $# -gt 0 ]; do
    case $1 in
        --set) [ $# -ge 2 ] || die "--set needs key.path=value"; SETS+=(--set "$2"); shift 2 ;;
        --set=*) SETS+=(--set "${1#--set=}"); shift ;;
        --model) [ $# -ge 2 ] || die "--model needs LABEL=RUN_DIR"; MODELS+=(--model "$2"); shift 2 ;;
        *) die "argument '$1': expected --set key.path=value or --model LABEL=RUN_DIR" ;;
    esac
done
[ -x "$MILLSIM" ] || die "MILLSIM=$MILLSIM: not an executable (build millsim or set MILLSIM)"
[ -f "$CASE" ] || die "$CASE: no such case file"

RUN=$OUT/run
FIRST=$OUT/first-half
THREAD_ARGS=(); [ "$THREADS" -gt 0 ] && THREAD_ARGS=(--threads "$THREADS")

# The resolved window of a case file and overrides (the run's own case.toml once it exists):
# prints "MIDDLE END" in s.
window() {
    "$PY" - "$@" <<'EOF'
import sys, tomllib
path, sets = sys.argv[1], sys.argv[2:]
try:
    with open(path, "rb") as f:
        case = tomllib.load(f)
    for s in sets:
        key, _, text = s.partition("=")
        node = case
        *parents, last = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = tomllib.loads("v = " + text)["v"]
    end = float(case["time"]["end"])
    start = float(case.get("average", {}).get("start", case["time"].get("settle", 0.0)))
except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as e:
    sys.exit(f"run_with_window_halves.sh: error: {path}: cannot read the window "
             f"(average.start, time.end): {e!r}")
if not start < end:
    sys.exit(f"run_with_window_halves.sh: error: {path}: average.start = {start} is not "
             f"before time.end = {end}")
print(repr(start + 0.5 * (end - start)), repr(end))
EOF
}

# A summary's key, or "" when there is none.
summary() {
    "$PY" -c 'import json,sys
try: print(json.load(open(sys.argv[1]))[sys.argv[2]])
except Exception: print("")' "$RUN/summary.json" "$1"
}

if [ -f "$RUN/case.toml" ]; then
    read -r MIDDLE END < <(window "$RUN/case.toml") || exit 2
else
    OVERRIDES=()
    for ((k = 1; k < ${#SETS[@]}; k += 2)); do OVERRIDES+=("${SETS[k]}"); done
    read -r MIDDLE END < <(window "$CASE" "${OVERRIDES[@]}") || exit 2
fi
[ -n "${MIDDLE:-}" ] || exit 2

# 1. To the middle of the window.
if [ ! -f "$RUN/checkpoint/state.bin" ]; then
    [ "$(summary status)" = complete ] && die "$RUN is complete but has no first half: it was not run by $PROG; choose another OUT"
    FORCE=(); [ -e "$RUN" ] && FORCE=(--force)  # started, but no checkpoint yet: nothing to keep
    mkdir -p "$OUT"
    "$MILLSIM" run "$CASE" --out "$RUN" "${THREAD_ARGS[@]}" "${SETS[@]}" "${FORCE[@]}" \
        --stop-at "$MIDDLE" || exit $?
    read -r MIDDLE END < <(window "$RUN/case.toml") || exit 2
fi
# Whether the run stands before the middle: millsim stops the charge's models at the DEM step
# nearest the time, rounded up to a coupling interval, and pure VOF at the first step at or past it.
before_middle() {
    "$PY" -c 'import json,sys
j = json.load(open(sys.argv[1])); middle = float(sys.argv[2])
if j["status"] == "complete": sys.exit(1)
if j.get("dem_steps") is None:
    sys.exit(0 if j["simulated_time_s"] < middle * (1 - 1e-12) else 1)
interval = j.get("coupling_interval_dem_steps") or 1
stop = -(-round(middle / j["dem_dt_s"]) // interval) * interval
sys.exit(0 if j["dem_steps"] < stop else 1)' "$RUN/summary.json" "$MIDDLE"
}
while [ ! -d "$FIRST" ] && before_middle; do
    "$MILLSIM" resume "$RUN" "${THREAD_ARGS[@]}" --stop-at "$MIDDLE" || exit $?
done

# 2. The copy at the middle (taken whole under a temporary name, then renamed).
if [ ! -d "$FIRST" ]; then
    [ "$(summary status)" = interrupted ] ||
        die "$RUN is past the middle of its window ($MIDDLE s) without $FIRST: run the case again into a new OUT"
    rm -rf "$FIRST.partial"
    mkdir -p "$FIRST.partial"
    for entry in "$RUN"/*; do
        case $(basename "$entry") in checkpoint | vtk) continue ;; esac
        cp -a "$entry" "$FIRST.partial/" || die "cannot copy $entry into $FIRST.partial"
    done
    mv "$FIRST.partial" "$FIRST" || die "cannot rename $FIRST.partial"
fi

# 3. To the end.
if [ "$(summary status)" != complete ]; then
    "$MILLSIM" resume "$RUN" "${THREAD_ARGS[@]}" || exit $?
fi

# 4. The halves.
"$PY" "$HERE/window_halves.py" "$FIRST" "$RUN" --second-half "$OUT/second-half" \
    --millsim "$MILLSIM" --out "$OUT/window_halves.md" --png "$OUT/window_halves.png" \
    "${MODELS[@]}" || exit $?
cat "$OUT/window_halves.md"
