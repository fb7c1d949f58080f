#!/usr/bin/env bash
# The quick slice with 8 STL lifter bars on one core, in turn in one run, so that the ratios are
# measured on the same machine in the same minutes. Each round times, one job after the other:
#   LIGGGHTS 3.8, 1 rank, with the same STL file as millsim (bench/liggghts/in.quick_liner);
#   millsim, 1 thread, cases/quick/dem_liner.toml (the STL liner);
#   millsim, 1 thread, its parametric twin (mill.lifters.* instead of the [[mill.liner]] table);
#   in the first SMOOTH rounds also the smooth quick slice in both codes (in.quick_slice,
#   cases/quick/dem.toml).
# Every job is the whole job: insert 8,307 balls, settle 0.4 s with the mill at rest, turn NROT
# steps (64,750 = one revolution), dt 2e-5 s, skin 1.5 mm, the same E, nu, e, mu. The millsim
# cases run without their [wear] table (LIGGGHTS computes no wear) and without VTK, plots and
# checkpoints. Measured: millsim's wall_time_s (summary.json), LIGGGHTS' whole-job wall s
# (bench/liggghts/run.sh).
# Usage: bench/liner_side_by_side.sh [BUILD]
#   REPS=3  NROT=64750  SMOOTH=0  WRAP="" (a command that each timed job runs under, for example
#   /tmp/prof/quiet.sh, which stops the machine's other work while the job runs)
# Requires the Debian package liggghts. Prints Markdown tables (also BUILD/bench/liner_side_by_side.md).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "${1:-build}" && pwd)
REPS=${REPS:-3}
NROT=${NROT:-64750}
SMOOTH=${SMOOTH:-0}
WRAP=${WRAP:-}
PY=/usr/bin/python3
OUT=$BUILD/bench/liner_side_by_side
mkdir -p "$OUT/cases"
command -v liggghts > /dev/null || { echo "bench: the Debian package liggghts is needed" >&2; exit 1; }
END=$($PY -c "print(0.4 + $NROT * 2e-5)")

# The millsim cases: dem_liner.toml without [wear] (the liner file made absolute), and its twin
# with the bars of the STL's generator (cases/quick/dem_liner.toml's header) as parametric lifters.
$PY - "$ROOT/cases/quick/dem_liner.toml" "$OUT/cases" <<'EOF'
import os, re, sys
src, out = sys.argv[1:3]
text = open(src).read()
folder = os.path.dirname(os.path.abspath(src))
text = re.sub(r"\n\[wear\]\n.*", "\n", text, flags=re.S)
stl = re.sub(r'file = "liners/lifters8.stl".*', f'file = "{folder}/liners/lifters8.stl"', text)
assert stl != text, "dem_liner.toml: the liner's file line has changed"
open(os.path.join(out, "stl.toml"), "w").write(stl)
bars = re.sub(r"\n\[\[mill\.liner\]\]\n(.*\n)*?\n", "\n", text)
assert "[[mill.liner]]" not in bars
bars = bars.replace("speed = 4.852", "lifters.count = 8\nlifters.height = 0.015\n"
                    "lifters.width = 0.015\nlifters.face_angle_deg = 10.0\nspeed = 4.852", 1)
open(os.path.join(out, "bars.toml"), "w").write(bars)
EOF

millsim_job() {  # CASE TAG -> wall seconds of the whole job; keeps OUT/millsim.TAG/summary.json
  local work=$OUT/millsim.$2
  rm -rf "$work"
  $WRAP "$BUILD/millsim" run "$1" --out "$work" --threads 1 --quiet \
    --set time.end="$END" --set average.start=0.4 --set time.dem_step=2e-5 \
    --set output.vtk=false --set output.plots=false --set output.checkpoint_every=0 > /dev/null
  $PY -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_time_s'])" "$work/summary.json"
}
liggghts_job() {  # STEP(liner|quick) TAG -> whole-job wall seconds (bench/liggghts/run.sh)
  OUT="$OUT/liggghts" NPS=1 QREPEATS=1 TAG=".$2" IDLE_WAIT=0 QNROT="$NROT" LNROT="$NROT" \
    $WRAP bash "$ROOT/bench/liggghts/run.sh" "$1" > /dev/null
  awk '/^WALL_SECONDS/{print $2}' "$OUT/liggghts/$1/job.np1.r1.$2.out"
}

OUT="$OUT/liggghts" bash "$ROOT/bench/liggghts/run.sh" stl > /dev/null
lig=() stl=() bars=() ligs=() smooth=()
for rep in $(seq "$REPS"); do
  lig+=("$(liggghts_job liner "r$rep")")
  stl+=("$(millsim_job "$OUT/cases/stl.toml" "stl.r$rep")")
  bars+=("$(millsim_job "$OUT/cases/bars.toml" "bars.r$rep")")
  if [ "$rep" -le "$SMOOTH" ]; then
    ligs+=("$(liggghts_job quick "r$rep")")
    smooth+=("$(millsim_job "$ROOT/cases/quick/dem.toml" "smooth.r$rep")")
  fi
  echo "bench: round $rep: LIGGGHTS ${lig[-1]} s, millsim STL ${stl[-1]} s, parametric ${bars[-1]} s" >&2
  if [ "$rep" -le "$SMOOTH" ]; then
    echo "bench: round $rep, smooth: LIGGGHTS ${ligs[-1]} s, millsim ${smooth[-1]} s" >&2
  fi
done

$PY - "$OUT" "${lig[*]}" "${stl[*]}" "${bars[*]}" "${ligs[*]:-}" "${smooth[*]:-}" <<'EOF' | tee "$BUILD/bench/liner_side_by_side.md"
import glob, json, re, statistics, sys
out = sys.argv[1]
runs = [list(map(float, a.split())) for a in sys.argv[2:]]
names = ["LIGGGHTS 3.8, 1 rank, STL liner", "millsim, 1 thread, STL liner",
         "millsim, 1 thread, parametric bars", "LIGGGHTS 3.8, 1 rank, smooth shell",
         "millsim, 1 thread, smooth shell"]
med = [statistics.median(r) if r else None for r in runs]
print("| quick slice, whole job, 1 core | wall s (median) | runs | LIGGGHTS with the STL liner / this |")
print("| --- | --- | --- | --- |")
for name, m, r in zip(names, med, runs):
    if r:
        print(f"| {name} | {m:.1f} | {', '.join(f'{x:.1f}' for x in r)} | {med[0] / m:.2f} |")
if runs[3]:
    print(f"\nSmooth shell, LIGGGHTS / millsim: {med[3] / med[4]:.2f}; "
          f"STL liner over smooth shell: LIGGGHTS {med[0] / med[3]:.2f}, millsim {med[1] / med[4]:.2f}")

# LIGGGHTS' time split of the settling and turning runs (Other = all fixes: mesh walls,
# move/mesh, integration), and the drive torque: minus the z torque of the particles on the
# meshes, averaged over the turning samples, against millsim's summary.json.
print("\n| run | LIGGGHTS part | settle s (%) | turn s (%) |")
print("| --- | --- | --- | --- |")
loop = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps")
part = re.compile(r"^(Pair|Neigh|Comm|Outpt|Other)\s+time \(%\) = ([0-9.eE+-]+) \(([0-9.eE+-]+)\)")
for log in sorted(glob.glob(f"{out}/liggghts/liner/log.job.*")):
    segs = []
    builds = []
    for line in open(log):
        if loop.search(line):
            segs.append({"Loop": float(loop.search(line).group(1))})
        m = part.match(line)
        if m:
            segs[-1][m.group(1)] = (float(m.group(2)), float(m.group(3)))
        if line.startswith("Neighbor list builds"):
            builds.append(int(line.split()[-1]))
    settle, turn = segs[-2], segs[-1]
    tag = log.split("log.job.")[1]
    for k in ["Loop", "Pair", "Neigh", "Comm", "Other"]:
        f = (lambda s: f"{s[k]:.1f}") if k == "Loop" else (lambda s: f"{s[k][0]:.1f} ({s[k][1]:.1f} %)")
        print(f"| {tag} | {k} | {f(settle)} | {f(turn)} |")
    print(f"| {tag} | list builds | {builds[-2]} | {builds[-1]} |")

print("\n| run | drive torque N m: total | shell | end plates | bars | power W |")
print("| --- | --- | --- | --- | --- | --- |")
for f in sorted(glob.glob(f"{out}/liggghts/liner/torque.*.txt")):
    rows = [list(map(float, l.split())) for l in open(f) if l.strip() and not l.startswith("#")]
    col = [-statistics.fmean(r[i] for r in rows) for i in (1, 2, 3)]
    print(f"| LIGGGHTS {f.split('torque.')[1][:-4]} ({len(rows)} samples) | {sum(col):.3f} | "
          f"{col[0]:.3f} | {col[1]:.3f} | {col[2]:.3f} | {sum(col) * 4.852:.2f} |")
for f in sorted(glob.glob(f"{out}/millsim.*/summary.json")):
    s = json.load(open(f))
    p = s["torque_by_part_Nm"]
    bars = s.get("torque_by_liner_Nm", {}).get("lifters", 0.0) + p.get("lifters", 0.0)
    print(f"| millsim {f.split('millsim.')[1].split('/')[0]} | {s['torque_Nm']:.3f} | "
          f"{p['shell']:.3f} | {p['end_plates']:.3f} | {bars:.3f} | {s['power_W']:.2f} |")
EOF
