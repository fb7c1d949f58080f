#!/bin/bash
# Test of tools/run_with_window_halves.sh and tools/window_halves.py on a short quick-DEM run.
#
#   1. The driver runs cases/quick/dem.toml with a 0.2 s window [0.3, 0.5] s: to the middle
#      with --stop-at, the copy, the resume, the halves.
#   2. Exactness of the split: the second half the tool derives from the whole and the first
#      half is compared with an independent run of the same case that averages only the
#      samples after the stop (average.start = the first sample step after it). Solid-fraction
#      map, particle velocities, near-shell profile and v_t line agree within the round-off of
#      the CSVs' printed digits (the bound propagated per cell from millsim's "%.6g"), the
#      centre of mass to 1e-12, shoulder and toe to 1e-3 deg, the centre of circulation to
#      1e-6 m. The two runs' final states are bit-identical (the stop and resume change nothing).
#      The same for the fluid's maps on a short two-way run (10 mm cells) and a short pure-VOF
#      run (with its slurry centre of mass, fluid v_t line and torque).
#   3. The driver again on the finished OUT: nothing is rerun.
#   4. Bad input is refused with one line naming the file and key, exit 2.
#
# Usage: tools/test_window_halves.sh [MILLSIM]   (default: $MILLSIM, then build/millsim)
#        KEEP_DIR=/some/dir tools/test_window_halves.sh   (outputs kept there)
set -u
PY=/usr/bin/python3
HERE=$(cd "$(dirname "$0")" && pwd)
export MILLSIM=${1:-${MILLSIM:-$HERE/../build/millsim}}
CASE=$HERE/../cases/quick/dem.toml
SHORT=(--set time.settle=0.3 --set average.start=0.3 --set time.end=0.5
       --set output.vtk=false --set output.plots=false)

if [ -n "${KEEP_DIR:-}" ]; then
    WORK=$KEEP_DIR
    mkdir -p "$WORK"
else
    WORK=$(mktemp -d "${TMPDIR:-/tmp}/test_window_halves.XXXXXX") || exit 1
    trap 'rm -rf "$WORK"' EXIT
fi
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# 1. The driver.
OUT=$WORK/halves
rm -rf "$OUT"
if ! "$HERE/run_with_window_halves.sh" "$CASE" "$OUT" 1 "${SHORT[@]}" > "$WORK/driver.log" 2>&1; then
    tail -5 "$WORK/driver.log"
    echo "FAIL: the driver"; exit 1
fi
for f in first-half/summary.json second-half/fields/transverse.csv window_halves.md window_halves.png; do
    [ -s "$OUT/$f" ] || fail "no $OUT/$f"
done
[ -e "$OUT/first-half/checkpoint" ] || [ -e "$OUT/first-half/vtk" ] && fail "first-half holds a checkpoint or vtk"

# 2. The independent run of the second half.
START=$("$PY" -c 'import json,sys
f = json.load(open(sys.argv[1])); dt = f["dem_dt_s"]
start = round(f["average_window_s"][0] / dt); stop = f["dem_steps"]; every = round(1e-3 / dt)
print(repr((start + ((stop - start) // every + 1) * every) * dt))' "$OUT/first-half/summary.json")
"$MILLSIM" run "$CASE" --out "$WORK/independent" --threads 1 --quiet "${SHORT[@]}" \
    --set average.start="$START" || { echo "FAIL: the independent run"; exit 1; }

"$PY" - "$OUT" "$WORK/independent" <<'EOF' || failures=$((failures + 1))
import csv, json, math, sys
out, ind = sys.argv[1:3]
PRINTED = 5e-6  # relative round-off of "%.6g"

def table(path):
    rows = list(csv.reader(open(path)))
    return {name: [float(r[k]) if r[k] else None for r in rows[1:]]
            for k, name in enumerate(rows[0])}

def summary(path):
    return json.load(open(path + "/summary.json"))

W, H1, H2, I = (f"{out}/run", f"{out}/first-half", f"{out}/second-half", ind)
sW, s1, s2, sI = (summary(p) for p in (W, H1, H2, I))
n, n1 = sW["average_samples"], s1["average_samples"]
bad = []
if sI["average_samples"] != n - n1:
    bad.append(f"independent run has {sI['average_samples']} samples, the second half {n - n1}")
if sI["state_digest"] != sW["state_digest"]:
    bad.append(f"state digest {sW['state_digest']} after stop and resume, {sI['state_digest']} "
               "uninterrupted")

mW, m1, m2, mI = (table(p + "/fields/transverse.csv") for p in (W, H1, H2, I))
n2 = n - n1
worst = {"solid_fraction": 0.0, "velocity": 0.0}
velocity_bound = {}  # per cell, the larger component's
for c in range(len(mI["x_m"])):
    fI, fT = mI["solid_fraction"][c], m2["solid_fraction"][c]
    if (fI is None) != (fT is None):
        bad.append(f"cell {c}: solid_fraction {fT} derived, {fI} independent")
        continue
    if fI is None:
        continue
    fW, f1 = mW["solid_fraction"][c], m1["solid_fraction"][c]
    bound = PRINTED * ((n * abs(fW) + n1 * abs(f1)) / n2 + abs(fI)) + 1e-12
    worst["solid_fraction"] = max(worst["solid_fraction"], abs(fT - fI) / bound)
    for axis in ("x", "y"):
        name = f"particle_v{axis}_m_s"
        vI, vT = mI[name][c], m2[name][c]
        if vT is None:
            # Allowed only where a half's share is hidden: a non-zero fraction without a
            # printed velocity in the whole or the first half.
            hidden = any(m[name][c] is None and m["solid_fraction"][c] != 0.0 for m in (mW, m1))
            if vI is not None and not hidden:
                bad.append(f"cell {c}: no derived {name}, independent {vI}")
            continue
        if vI is None:
            bad.append(f"cell {c}: derived {name} {vT}, none independent")
            continue
        vW, v1 = mW[name][c] or 0.0, m1[name][c] or 0.0
        momentum = n * fW * vW - n1 * f1 * v1
        weight = n2 * fT
        d_momentum = 2 * PRINTED * (n * abs(fW * vW) + n1 * abs(f1 * v1))
        d_weight = PRINTED * (n * abs(fW) + n1 * abs(f1))
        bound = (d_momentum + abs(momentum / weight) * d_weight) / weight + PRINTED * abs(vI) + 1e-12
        velocity_bound[c] = max(velocity_bound.get(c, 0.0), bound)
        worst["velocity"] = max(worst["velocity"], abs(vT - vI) / bound)

shW, sh1, sh2, shI = (table(p + "/profiles/shell_solid_fraction.csv") for p in (W, H1, H2, I))
worst["shell"] = 0.0
for k, fI in enumerate(shI["solid_fraction"]):
    bound = PRINTED * ((n * abs(shW["solid_fraction"][k]) + n1 * abs(sh1["solid_fraction"][k])) / n2
                       + abs(fI)) + 1e-12
    worst["shell"] = max(worst["shell"], abs(sh2["solid_fraction"][k] - fI) / bound)

# The line: bilinear in the four cells around each point (weights summing to one), so within
# the largest of their velocity bounds.
lT, lI = (table(p + "/profiles/tangential_velocity.csv") for p in (H2, I))
cells = round(math.sqrt(len(mI["x_m"])))
R = 0.5 * sW["mill_diameter_m"]
h = 2 * R / cells
ex, ey = (x / math.hypot(*sI["charge_centre_of_mass_m"]) for x in sI["charge_centre_of_mass_m"])

def line_bound(s):
    fx, fy = ((R - s) * ex + R) / h - 0.5, ((R - s) * ey + R) / h - 0.5
    ix, iy = math.floor(fx), math.floor(fy)
    return max(velocity_bound.get((iy + dy) * cells + ix + dx, math.inf)
               for dx in (0, 1) for dy in (0, 1))

worst["v_t line"] = 0.0
if len(lT["s_m"]) != len(lI["s_m"]):
    bad.append(f"v_t line: {len(lT['s_m'])} points derived, {len(lI['s_m'])} independent")
for k, (a, b) in enumerate(zip(lT["particle_vt_m_s"], lI["particle_vt_m_s"])):
    if (a is None) != (b is None):
        bad.append(f"v_t line point {k}: {a} derived, {b} independent")
    elif a is not None:
        bound = line_bound(lI["s_m"][k]) + PRINTED * abs(b) + 1e-12
        worst["v_t line"] = max(worst["v_t line"], abs(a - b) / bound)

com = max(abs(a - b) for a, b in zip(s2["charge_centre_of_mass_m"], sI["charge_centre_of_mass_m"]))
if com > 1e-12:
    bad.append(f"centre of mass differs by {com:.3g} m (tolerance 1e-12)")
for key in ("shoulder_angle_deg", "toe_angle_deg"):
    if abs(s2[key] - sI[key]) > 1e-3:
        bad.append(f"{key}: {s2[key]} derived, {sI[key]} independent (tolerance 1e-3)")
coc = math.dist(s2["centre_of_circulation_m"], sI["centre_of_circulation_m"])
if coc > 1e-6:
    bad.append(f"centre of circulation differs by {coc:.3g} m (tolerance 1e-6)")
for name, ratio in worst.items():
    if ratio > 1.0:
        bad.append(f"{name}: largest difference {ratio:.3g} times its round-off bound")
print("exactness of the split (largest difference / round-off bound): " +
      ", ".join(f"{k} {v:.3f}" for k, v in worst.items()) +
      f"; centre of mass {com:.2g} m, samples {n1} + {n2}")
for b in bad[:10]:
    print("FAIL:", b)
sys.exit(1 if bad else 0)
EOF

# 2b. The fluid's split, on a short two-way run on 10 mm cells and a short pure-VOF run: an
#     independent run averaging from the stop (the fluid steps after it, as the second half's)
#     has the same slurry and fluid-velocity maps within the round-off of the printed digits;
#     pure VOF also the same slurry centre of mass, fluid v_t line and torque. (The two-way
#     independent run's charge maps hold the sample at the stop too: only its fluid is compared.)
fluid_split() {  # fluid_split NAME CASE --set ...
    local name=$1 case=$2; shift 2
    if ! "$HERE/run_with_window_halves.sh" "$case" "$WORK/$name" 1 "$@" > "$WORK/$name.log" 2>&1; then
        tail -5 "$WORK/$name.log"
        echo "FAIL: the driver on $case"; exit 1
    fi
    local stop
    stop=$("$PY" -c 'import json,sys
f = json.load(open(sys.argv[1]))
print(repr(f["dem_steps"] * f["dem_dt_s"] if f.get("dem_steps") else f["simulated_time_s"]))' \
        "$WORK/$name/first-half/summary.json")
    "$MILLSIM" run "$case" --out "$WORK/$name-independent" --threads 1 --quiet "$@" \
        --set average.start="$stop" || { echo "FAIL: the independent run of $case"; exit 1; }
    "$PY" - "$WORK/$name" "$WORK/$name-independent" <<'EOF2' || failures=$((failures + 1))
import csv, json, math, sys
out, ind = sys.argv[1:3]
PRINTED = 5e-6

def table(path, file):
    rows = list(csv.reader(open(path + file)))
    return {name: [float(r[k]) if r[k] else None for r in rows[1:]]
            for k, name in enumerate(rows[0])}

def summary(path):
    return json.load(open(path + "/summary.json"))

W, H1, H2, I = (f"{out}/run", f"{out}/first-half", f"{out}/second-half", ind)
sW, s1, s2, sI = (summary(p) for p in (W, H1, H2, I))
vof = sW["model"] == "vof"
bad = []
# The fluid's averaged time: pure VOF's window; with particles, its steps ending after the
# window's first DEM step.
if vof:
    kW, k1, kI = (s["average_window_s"][1] - s["average_window_s"][0] for s in (sW, s1, sI))
    if abs(kI - (kW - k1)) > 1e-12:
        bad.append(f"the independent run averages {kI} s, the second half {kW - k1} s")
else:
    def fluid_steps(s):
        start = round(s["average_window_s"][0] / s["dem_dt_s"])
        return s["dem_steps"] // 100 - start // 100
    kW, k1, kI = (fluid_steps(s) for s in (sW, s1, sI))
    if kI != kW - k1:
        bad.append(f"the independent run averages {kI} fluid steps, the second half {kW - k1}")
if sI.get("state_digest") != sW.get("state_digest") or \
        sI.get("fluid_state_digest") != sW.get("fluid_state_digest"):
    bad.append("the stopped and resumed run differs from the uninterrupted one")
mW, m1, m2, mI = (table(p, "/fields/transverse.csv") for p in (W, H1, H2, I))
worst = {"maps": 0.0}
velocity_bound = {}
for name in ("slurry_fraction", "fluid_vx_m_s", "fluid_vy_m_s"):
    for c, (a, b) in enumerate(zip(m2[name], mI[name])):
        if (a is None) != (b is None):
            bad.append(f"cell {c}: {name} {a} derived, {b} independent")
            continue
        if a is None:
            continue
        bound = PRINTED * ((kW * abs(mW[name][c]) + k1 * abs(m1[name][c])) / (kW - k1)
                           + abs(b)) + 1e-12
        worst["maps"] = max(worst["maps"], abs(a - b) / bound)
        if name != "slurry_fraction":
            velocity_bound[c] = max(velocity_bound.get(c, 0.0), bound)
report = ""
if vof:
    com = math.dist(s2["slurry_centre_of_mass_m"], sI["slurry_centre_of_mass_m"])
    if com > 1e-9:
        bad.append(f"slurry centre of mass differs by {com:.3g} m (tolerance 1e-9)")
    # The fluid's line through the slurry's centre of mass, bilinear in the four cells
    # around each point: within the largest of their bounds.
    lT, lI = (table(p, "/profiles/tangential_velocity.csv") for p in (H2, I))
    cells = round(math.sqrt(len(mI["x_m"])))
    R = 0.5 * sW["mill_diameter_m"]
    h = 2 * R / cells
    ex, ey = (x / math.hypot(*sI["slurry_centre_of_mass_m"]) for x in sI["slurry_centre_of_mass_m"])
    worst["v_t line"] = 0.0
    for s, a, b in zip(lI["s_m"], lT["fluid_vt_m_s"], lI["fluid_vt_m_s"]):
        if (a is None) != (b is None):
            bad.append(f"fluid v_t line at s = {s}: {a} derived, {b} independent")
        elif a is not None:
            fx, fy = ((R - s) * ex + R) / h - 0.5, ((R - s) * ey + R) / h - 0.5
            ix, iy = math.floor(fx), math.floor(fy)
            bound = max(velocity_bound.get((iy + dy) * cells + ix + dx, math.inf)
                        for dx in (0, 1) for dy in (0, 1)) + PRINTED * abs(b) + 1e-12
            worst["v_t line"] = max(worst["v_t line"], abs(a - b) / bound)
    # The torque balance: the same steps, so equal to round-off of the sums.
    torque = abs(s2["torque_Nm"] - sI["torque_Nm"])
    if torque > 1e-9 * abs(sI["torque_Nm"]) + 1e-15:
        bad.append(f"torque {s2['torque_Nm']} derived, {sI['torque_Nm']} independent")
    report = f"; slurry centre of mass {com:.2g} m, torque {torque:.2g} N m"
for name, ratio in worst.items():
    if ratio > 1.0:
        bad.append(f"{name}: largest difference {ratio:.3g} times its round-off bound")
print(f"exactness of the fluid's split ({sW['model']}; largest difference / round-off bound): "
      + ", ".join(f"{k} {v:.3f}" for k, v in worst.items()) + report
      + f"; weights {k1:.6g} + {kW - k1:.6g}")
for b in bad[:10]:
    print("FAIL:", b)
sys.exit(1 if bad else 0)
EOF2
}
fluid_split coupled "$HERE/../cases/quick/two_way.toml" --set fluid.cell_size=0.01 \
    --set time.settle=0.05 --set average.start=0.05 --set time.end=0.15 \
    --set output.vtk=false --set output.plots=false
fluid_split vof "$HERE/../cases/quick/vof.toml" --set time.settle=0.3 --set average.start=0.3 \
    --set time.end=0.5 --set output.vtk=false --set output.plots=false

# 3. The driver on a finished OUT reruns nothing.
before=$(stat -c %Y "$OUT/run/summary.json")
"$HERE/run_with_window_halves.sh" "$CASE" "$OUT" 1 "${SHORT[@]}" > "$WORK/again.log" 2>&1 ||
    fail "the driver on a finished OUT: $(tail -1 "$WORK/again.log")"
[ "$(stat -c %Y "$OUT/run/summary.json")" = "$before" ] || fail "the driver reran a finished run"
grep -q "^millsim: \(resuming\|.*particles\)" "$WORK/again.log" && fail "the driver ran millsim again"

# 4. Bad input: one line on stderr naming the file and the key, exit 2.
refused() {  # refused EXPECTED_TEXT ARGS...
    local expected=$1; shift
    "$PY" "$HERE/window_halves.py" "$@" --second-half "$WORK/bad-second" > /dev/null 2> "$WORK/err"
    local code=$?
    local lines; lines=$(wc -l < "$WORK/err")
    if [ $code -ne 2 ] || [ "$lines" -ne 1 ] || ! grep -qF -- "$expected" "$WORK/err"; then
        fail "window_halves.py $* : exit $code, $lines lines: $(head -2 "$WORK/err") (expected '$expected')"
    fi
}
cp -r "$OUT/first-half" "$WORK/no-samples"
"$PY" -c 'import json,sys; p=sys.argv[1]+"/summary.json"; j=json.load(open(p)); del j["average_samples"]; json.dump(j,open(p,"w"))' "$WORK/no-samples"
cp -r "$OUT/first-half" "$WORK/bad-header"
sed -i '1s/solid_fraction/solids/' "$WORK/bad-header/fields/transverse.csv"
cp -r "$OUT/first-half" "$WORK/other-case"
echo "# another case" >> "$WORK/other-case/case.toml"
refused "no-samples/summary.json: average_samples" "$WORK/no-samples" "$OUT/run"
refused "bad-header/fields/transverse.csv: header" "$WORK/bad-header" "$OUT/run"
refused "other-case/case.toml differs" "$WORK/other-case" "$OUT/run"
refused "average_window_s" "$OUT/run" "$OUT/run"
refused "no such run directory" "$WORK/nothing" "$OUT/run"
refused "status" "$OUT/first-half" "$OUT/first-half"

if [ $failures -ne 0 ]; then
    echo "$failures failure(s)"
    exit 1
fi
echo "ok"
