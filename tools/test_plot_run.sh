#!/bin/bash
# Self-test for tools/plot_run.py.
#
# Builds synthetic run directories under a mktemp dir and checks that
#   1. a complete run gives all six PNGs (the lifter wear profile of a run with [wear] too) (valid PNG files, no temp files left),
#   2. a sparse run (summary values null, slurry column empty, optional files
#      missing or empty) still gives the solid-fraction map and exits 0,
#   3. a run without fields/transverse.csv exits 1 naming that file.
#
# Usage: tools/test_plot_run.sh            (temporary files are removed)
#        KEEP_DIR=/some/dir tools/test_plot_run.sh   (outputs kept there)
set -u

PY=/usr/bin/python3
HERE=$(cd "$(dirname "$0")" && pwd)
PLOT="$HERE/plot_run.py"

if [ -n "${KEEP_DIR:-}" ]; then
    WORK=$KEEP_DIR
    mkdir -p "$WORK"
else
    WORK=$(mktemp -d "${TMPDIR:-/tmp}/test_plot_run.XXXXXX") || exit 1
    trap 'rm -rf "$WORK"' EXIT
fi

FULL=$WORK/full
SPARSE=$WORK/sparse
NOMAP=$WORK/nomap

"$PY" - "$FULL" "$SPARSE" "$NOMAP" <<'EOF' || { echo "FAIL: generator"; exit 1; }
import json, math, os, sys
import numpy as np

full, sparse, nomap = sys.argv[1:4]
D = 0.3
R = D / 2
h = 0.005
rng = np.random.default_rng(1)

# Charge: the part of the mill beyond a chord whose normal points to angle
# CHARGE_DIR (measured from the downward vertical, counter-clockwise), i.e. a
# circular segment lying in the lower right quadrant.
CHARGE_DIR = 40.0
d_chord = 0.035
n = np.array([math.sin(math.radians(CHARGE_DIR)), -math.cos(math.radians(CHARGE_DIR))])
half = math.degrees(math.acos(d_chord / R))
shoulder = CHARGE_DIR + half
toe = CHARGE_DIR - half
omega = 8.0                       # rad/s about the centre of circulation
cc = n * (d_chord + 0.3 * (R - d_chord))

def shell_point(phi):
    p = math.radians(phi)
    return np.array([R * math.sin(p), -R * math.cos(p)])

def write_csv(path, header, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join("" if (v is None or (isinstance(v, float) and math.isnan(v)))
                             else v if isinstance(v, str) else "%.6g" % v for v in r) + "\n")

def field_value(x, y):
    p = np.array([x, y])
    depth = p @ n - d_chord                         # > 0 inside the charge
    sf = 0.55 / (1 + math.exp(-depth / 0.004))      # smooth free surface
    sf += 0.01 * rng.random()
    rel = p - cc
    vx, vy = -omega * rel[1], omega * rel[0]        # rotation about cc (ccw)
    # slurry: fills part of the pores in the charge, plus a pool near the toe
    slurry = 0.35 * sf / 0.55
    pool = y < -0.11 and x < 0.02
    if pool:
        slurry = max(slurry, 0.9)
    fvx, fvy = 0.8 * vx, 0.8 * vy
    if pool and sf < 0.05:
        fvx, fvy = 0.15, 0.05
    return sf, vx, vy, slurry, fvx, fvy

header = ["x_m", "y_m", "solid_fraction", "particle_vx_m_s", "particle_vy_m_s",
          "slurry_fraction", "fluid_vx_m_s", "fluid_vy_m_s"]
centres = -R + h / 2 + h * np.arange(int(round(D / h)))
rows, rows_sparse = [], []
mass = np.zeros(3)
for x in centres:
    for y in centres:
        if x * x + y * y > R * R:
            rows.append([x, y] + [None] * 6)
            rows_sparse.append([x, y] + [None] * 6)
            continue
        sf, vx, vy, sl, fvx, fvy = field_value(x, y)
        rows.append([x, y, sf, vx, vy, sl, fvx, fvy])
        rows_sparse.append([x, y, sf, vx, vy, None, None, None])
        mass += sf * np.array([x, y, 1.0])
order = rng.permutation(len(rows))                 # rows in any order
com = mass[:2] / mass[2]

# ---- complete run -------------------------------------------------------
write_csv(os.path.join(full, "fields", "transverse.csv"), header,
          [rows[i] for i in order])

u = com / np.linalg.norm(com)
t = np.array([-u[1], u[0]])
s = np.arange(0, D + 1e-12, h)
tv = []
for si in s:
    p = R * u - si * u
    sf, vx, vy, sl, fvx, fvy = field_value(*p)
    if sf < 0.05:
        tv.append([si, None, None])
    else:
        tv.append([si, np.dot([vx, vy], t), np.dot([fvx, fvy], t) if sl > 0.1 else None])
write_csv(os.path.join(full, "profiles", "tangential_velocity.csv"),
          ["s_m", "particle_vt_m_s", "fluid_vt_m_s"], tv)

write_csv(os.path.join(full, "profiles", "lifter_wear_profile.csv"),
          ["part", "face", "height_m", "area_m2", "shear_work_rate_W", "impact_energy_rate_W",
           "wear_depth_rate_mm_per_1000h"],
          [[part, face, h, 1e-4, 0.1, 0.01, d * (1.0 + h / 0.015)]
           for part, d in (("lifter_bars", 2e-4), ("lifters", 3e-4))
           for face in ("leading", "trailing") for h in (0.002, 0.006, 0.010, 0.014)])

edges = np.logspace(-7, -1, 31)
lo, hi = edges[:-1], edges[1:]
mid = np.sqrt(lo * hi)
pp = 4e3 * (mid / 1e-7) ** -0.6 * np.exp(-mid / 5e-3)
pw = 6e2 * (mid / 1e-7) ** -0.45 * np.exp(-mid / 1.5e-2)
spec = []
for i in range(lo.size):
    a = pp[i] if pp[i] > 1e-2 else 0.0
    b = pw[i] if pw[i] > 1e-2 else 0.0
    if i == 3:
        b = None                                    # undefined cell
    spec.append([lo[i], hi[i], a, b])
write_csv(os.path.join(full, "spectra", "collision_energy.csv"),
          ["energy_low_J", "energy_high_J", "particle_particle_per_s",
           "particle_wall_per_s"], spec)

ang = np.arange(-180, 180, 2.0)
shell = []
for a in ang:
    # inside the toe..shoulder arc the shell is covered by the charge
    w = 1 / (1 + math.exp(-(a - toe) / 4)) / (1 + math.exp((a - shoulder) / 6))
    shell.append([a, 0.02 + 0.58 * w + 0.01 * rng.standard_normal()])
write_csv(os.path.join(full, "profiles", "shell_solid_fraction.csv"),
          ["angle_deg", "solid_fraction"], shell)

summary = {
    "model": "synthetic DEM",
    "average_window_s": [2.0, 4.0],
    "mill_diameter_m": D,
    "centre_of_circulation_m": [float(cc[0]), float(cc[1])],
    "charge_centre_of_mass_m": [float(com[0]), float(com[1])],
    "shoulder_angle_deg": shoulder,
    "toe_angle_deg": toe,
    "bulk_solid_fraction": 0.55,
    "power_draw_W": None,
    "slurry_density_kg_m3": None,
}
with open(os.path.join(full, "summary.json"), "w") as f:
    json.dump(summary, f, indent=1)

# ---- sparse run: nulls, empty slurry column, optional files missing/empty --
write_csv(os.path.join(sparse, "fields", "transverse.csv"), header,
          [rows_sparse[i] for i in order])
write_csv(os.path.join(sparse, "profiles", "tangential_velocity.csv"),
          ["s_m", "particle_vt_m_s", "fluid_vt_m_s"], [])      # header only
os.makedirs(os.path.join(sparse, "spectra"), exist_ok=True)
open(os.path.join(sparse, "spectra", "collision_energy.csv"), "w").close()  # 0 bytes
write_csv(os.path.join(sparse, "profiles", "shell_solid_fraction.csv"),
          ["angle_deg"], [[a] for a in ang])                   # column missing
with open(os.path.join(sparse, "summary.json"), "w") as f:
    json.dump({"model": None, "average_window_s": None, "mill_diameter_m": D,
               "centre_of_circulation_m": None, "charge_centre_of_mass_m": [None, None],
               "shoulder_angle_deg": None, "toe_angle_deg": None,
               "bulk_solid_fraction": None}, f)

# ---- run without the transverse field ------------------------------------
os.makedirs(nomap, exist_ok=True)
with open(os.path.join(nomap, "summary.json"), "w") as f:
    json.dump(summary, f)
EOF

fail=0
is_png() {   # file exists, non-empty, PNG signature
    [ -s "$1" ] && [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]
}

# 1. complete run
out=$("$PY" "$PLOT" "$FULL" 2>"$WORK/full.err"); rc=$?
echo "$out"
[ $rc -eq 0 ] || { echo "FAIL: full run exited $rc"; cat "$WORK/full.err"; fail=1; }
for f in solid_fraction_map slurry_fraction_map tangential_velocity \
         collision_energy_spectrum shell_solid_fraction lifter_wear_profile; do
    if ! is_png "$FULL/plots/$f.png"; then
        echo "FAIL: missing or invalid $f.png"; fail=1
    fi
    grep -q "plots/$f.png" <<<"$out" || { echo "FAIL: $f.png not reported"; fail=1; }
done
n=$(grep -c . <<<"$out")
[ "$n" -eq 6 ] || { echo "FAIL: expected 6 output lines, got $n"; fail=1; }
if ls -A "$FULL/plots" | grep -q '\.tmp$'; then echo "FAIL: temp file left"; fail=1; fi

# 2. sparse run
out=$("$PY" "$PLOT" "$SPARSE" 2>"$WORK/sparse.err"); rc=$?
echo "$out"
[ $rc -eq 0 ] || { echo "FAIL: sparse run exited $rc"; cat "$WORK/sparse.err"; fail=1; }
is_png "$SPARSE/plots/solid_fraction_map.png" || { echo "FAIL: sparse map missing"; fail=1; }
for f in slurry_fraction_map tangential_velocity collision_energy_spectrum \
         shell_solid_fraction; do
    [ -e "$SPARSE/plots/$f.png" ] && { echo "FAIL: sparse run drew $f.png"; fail=1; }
done
grep -q Traceback "$WORK/sparse.err" && { echo "FAIL: traceback"; cat "$WORK/sparse.err"; fail=1; }

# 3. no transverse.csv
"$PY" "$PLOT" "$NOMAP" >"$WORK/nomap.out" 2>"$WORK/nomap.err"; rc=$?
[ $rc -eq 1 ] || { echo "FAIL: no-map run exited $rc (want 1)"; fail=1; }
[ "$(wc -l <"$WORK/nomap.err")" -eq 1 ] && grep -q "transverse.csv" "$WORK/nomap.err" \
    || { echo "FAIL: no-map message:"; cat "$WORK/nomap.err"; fail=1; }

if [ $fail -ne 0 ]; then
    echo "test_plot_run: FAILED"
    exit 1
fi
echo "test_plot_run: OK"
exit 0
