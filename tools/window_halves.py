#!/usr/bin/python3
"""Is a run's averaging window long enough?  The two halves of the window against each other.

Usage:
  tools/window_halves.py FIRST_HALF WHOLE [--second-half DIR] [--model LABEL=RUN_DIR ...]
                         [--out REPORT.md] [--png FIGURE.png] [--millsim PATH]

FIRST_HALF is a copy of a run's directory taken when it stopped (`--stop-at`) inside its
averaging window; WHOLE is the same run resumed to its end.  Every average millsim writes is a
sum over samples (the charge's maps, shell profile and centre of mass: over `average_samples`
samples; its torque: over the window's DEM steps; the fluid's maps and torque: over the fluid
steps' time) divided by their weight, so the second half's average follows exactly from the
whole and the first:  W = (n1 H1 + n2 H2) / (n1 + n2),  H2 = (n W - n1 H1) / n2.
The charge's velocity is volume-weighted (docs/model.md, "Analysis"), so its sums are
n * solid_fraction * v.  The v_t line, shoulder, toe and centre of circulation are not sums:
they are recomputed for H2 from its maps by the definitions of docs/model.md, and the same
code, run on WHOLE and FIRST_HALF, must reproduce the values millsim wrote for them (else the
tool stops: its definitions no longer follow millsim's).

The second half is written as a run directory (--second-half, default WHOLE/../second-half):
summary.json, fields/transverse.csv, profiles/tangential_velocity.csv,
profiles/shell_solid_fraction.csv.  The RMS differences are `millsim compare`'s own (run with
the first half as reference); with --model runs, the same differences between each pair of
models, so the report reads "window noise against model differences".

Writes a markdown table (stdout, or --out) and a PNG (--png: the maps of H1 - H2 and the v_t
lines).  Bad input: one line naming the file, the key and what was expected; exit 2.
"""

import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

PROG = "window_halves.py"

# docs/model.md, "Analysis" (src/analysis/charge_statistics.cpp): the thresholds of the map.
VELOCITY_THRESHOLD = 1e-3  # below this solid fraction a cell has no velocity
CHARGE_THRESHOLD = 0.3     # a cell belongs to the charge above this
# Relative round-off of a value printed by millsim's "%.6g".
PRINTED = 5e-6

TRANSVERSE = ["x_m", "y_m", "solid_fraction", "particle_vx_m_s", "particle_vy_m_s",
              "slurry_fraction", "fluid_vx_m_s", "fluid_vy_m_s"]
TANGENTIAL = ["s_m", "particle_vt_m_s", "fluid_vt_m_s"]
SHELL = ["angle_deg", "solid_fraction"]


class InputError(Exception):
    pass


def fail(message, code=2):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    sys.exit(code)


# --------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------

def read_csv(path, header):
    """Columns of a millsim CSV as lists of floats (None where empty)."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file (expected a millsim {os.path.basename(path)})")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows or [c.strip() for c in rows[0]] != header:
        got = ",".join(rows[0]) if rows else "nothing"
        raise InputError(f"{path}: header '{got}': expected '{','.join(header)}'")
    cols = {name: [] for name in header}
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{path}:{number}: {len(row)} cells: expected {len(header)}")
        for name, cell in zip(header, row):
            cell = cell.strip()
            try:
                cols[name].append(float(cell) if cell else None)
            except ValueError:
                raise InputError(f"{path}:{number}: {name} = '{cell}': expected a number or "
                                 "an empty cell") from None
    return cols


def number(j, key, path, allow_null=False):
    v = j.get(key)
    if v is None and allow_null:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{path}: {key} = {json.dumps(v)}: expected a number")
    return float(v)


def pair(j, key, path, allow_null=False):
    v = j.get(key)
    if v is None and allow_null:
        return None
    if (not isinstance(v, list) or len(v) != 2
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
        raise InputError(f"{path}: {key} = {json.dumps(v)}: expected [a, b] (numbers)")
    return (float(v[0]), float(v[1]))


class Run:
    """What the halves need of a run directory."""

    def __init__(self, path):
        self.path = path
        file = os.path.join(path, "summary.json")
        if not os.path.isdir(path):
            raise InputError(f"{path}: no such run directory")
        try:
            with open(file, encoding="utf-8") as f:
                j = json.load(f)
        except OSError:
            raise InputError(f"{file}: cannot read (not a millsim run directory)") from None
        except ValueError as e:
            raise InputError(f"{file}: not valid JSON ({e})") from None
        if not isinstance(j, dict):
            raise InputError(f"{file}: expected a JSON object")
        self.summary, self.summary_file = j, file
        self.model = j.get("model")
        if self.model not in ("dem", "vof", "one_way", "two_way"):
            raise InputError(f"{file}: model = {json.dumps(self.model)}: expected dem, vof, "
                             "one_way or two_way")
        self.has_charge = self.model != "vof"
        self.has_fluid = self.model != "dem"
        self.status = j.get("status")
        self.window = pair(j, "average_window_s", file)
        self.radius = 0.5 * number(j, "mill_diameter_m", file)
        self.omega = number(j, "mill_speed_rad_s", file)
        if self.has_charge:
            self.samples = number(j, "average_samples", file)
            self.com = pair(j, "charge_centre_of_mass_m", file, allow_null=True)
            self.torque_charge = number(j, "torque_charge_Nm" if self.has_fluid else "torque_Nm",
                                        file, allow_null=True)
            self.shell = read_csv(os.path.join(path, "profiles", "shell_solid_fraction.csv"),
                                  SHELL)
        if self.has_fluid:
            self.fluid_dt = number(j, "fluid_dt_s", file)
            self.torque_fluid = number(j, "torque_fluid_Nm" if self.has_charge else "torque_Nm",
                                       file, allow_null=True)
            self.slurry_com = pair(j, "slurry_centre_of_mass_m", file, allow_null=True)
        self.maps = read_csv(os.path.join(path, "fields", "transverse.csv"), TRANSVERSE)
        self.line = read_csv(os.path.join(path, "profiles", "tangential_velocity.csv"),
                             TANGENTIAL)
        with open(os.path.join(path, "case.toml"), encoding="utf-8") as f:
            self.case_text = f.read()


# --------------------------------------------------------------------------
# The figures of docs/model.md, "Analysis", from a map (a dict of columns on the square grid)
# --------------------------------------------------------------------------

class Grid:
    """The square map grid: row k of the CSV is cell (k % n, k // n), centres from -R."""

    def __init__(self, maps, radius, where):
        self.n = int(round(math.sqrt(len(maps["x_m"]))))
        if self.n * self.n != len(maps["x_m"]) or self.n < 1:
            raise InputError(f"{where}: {len(maps['x_m'])} rows: expected a square map")
        self.radius, self.h = radius, 2.0 * radius / self.n
        for k, (x, y) in enumerate(zip(maps["x_m"], maps["y_m"])):
            cx, cy = self.centre(k % self.n), self.centre(k // self.n)
            if x is None or y is None or abs(x - cx) > 1e-5 * radius or abs(y - cy) > 1e-5 * radius:
                raise InputError(f"{where}:{k + 2}: x_m, y_m = {x}, {y}: expected the cell "
                                 f"centre ({cx:.6g}, {cy:.6g}) of a {self.n} x {self.n} map")

    def centre(self, i):
        return -self.radius + (i + 0.5) * self.h

    def inside(self, ix, iy):
        return math.hypot(self.centre(ix), self.centre(iy)) < self.radius


def value(maps, name, g, ix, iy):
    return maps[name][iy * g.n + ix]


def particle_velocity(maps, g, ix, iy):
    vx, vy = value(maps, "particle_vx_m_s", g, ix, iy), value(maps, "particle_vy_m_s", g, ix, iy)
    return None if vx is None or vy is None else (vx, vy)


def fluid_velocity(maps, g, ix, iy):
    vx, vy = value(maps, "fluid_vx_m_s", g, ix, iy), value(maps, "fluid_vy_m_s", g, ix, iy)
    return None if vx is None or vy is None else (vx, vy)


def tangential_line(maps, g, through, velocity_of):
    """v_t along the line through the axis and `through`, s from the shell inwards in steps of
    half a cell; bilinear in the map where all four corners have a velocity (velocity_of says
    whether a cell has one: the charge's inside the mill above the threshold, the fluid's where
    it has fluid)."""
    d = math.hypot(*through)
    if d == 0.0:
        return [], []
    ex, ey = through[0] / d, through[1] / d
    tx, ty = -ey, ex  # z x e: the shell's direction at s = 0
    R, ds = g.radius, 0.5 * g.h
    s_values, vt = [], []
    k = 0
    while k * ds <= 2.0 * R + 1e-12:
        s = k * ds
        x, y = (R - s) * ex, (R - s) * ey
        fx, fy = (x + R) / g.h - 0.5, (y + R) / g.h - 0.5
        ix, iy = math.floor(fx), math.floor(fy)
        v = None
        if 0 <= ix and 0 <= iy and ix + 1 < g.n and iy + 1 < g.n:
            wx, wy = fx - ix, fy - iy
            v = [0.0, 0.0]
            for dy in (0, 1):
                for dx in (0, 1):
                    c = velocity_of(ix + dx, iy + dy)
                    if c is None:
                        v = None
                        break
                    w = (wx if dx else 1.0 - wx) * (wy if dy else 1.0 - wy)
                    v[0] += w * c[0]
                    v[1] += w * c[1]
                if v is None:
                    break
        s_values.append(s)
        vt.append(None if v is None else v[0] * tx + v[1] * ty)
        k += 1
    return s_values, vt


def charge_line(maps, g, com):
    def velocity_of(ix, iy):
        if not g.inside(ix, iy):
            return None
        f = value(maps, "solid_fraction", g, ix, iy)
        return particle_velocity(maps, g, ix, iy) if f is not None and f > VELOCITY_THRESHOLD \
            else None
    return tangential_line(maps, g, com, velocity_of)


def fluid_line(maps, g, through):
    return tangential_line(maps, g, through, lambda ix, iy: fluid_velocity(maps, g, ix, iy))


def interior_cells(maps, g):
    def charge(ix, iy):
        f = value(maps, "solid_fraction", g, ix, iy)
        return g.inside(ix, iy) and f is not None and f > CHARGE_THRESHOLD
    return [(ix, iy) for iy in range(2, g.n - 2) for ix in range(2, g.n - 2)
            if all(charge(ix + dx, iy + dy) for dy in range(-2, 3) for dx in range(-2, 3))]


def charge_figures(maps, g, shell, com):
    """Bulk solid fraction, shoulder, toe (deg) and centre of circulation (m), or None each."""
    cells = interior_cells(maps, g)
    out = {"bulk": None, "shoulder": None, "toe": None, "coc": None}
    if not cells or com is None:
        return out
    values = sorted(value(maps, "solid_fraction", g, ix, iy) for ix, iy in cells)
    out["bulk"] = bulk = values[len(values) // 2]
    # Shoulder and toe from the near-shell profile, from its fullest bin near the CoM.
    f = shell["solid_fraction"]
    angles = shell["angle_deg"]
    n = len(f)
    com_angle = math.degrees(math.atan2(com[0], -com[1]))
    centre = min(max(int((com_angle + 180.0) / 360.0 * n), 0), n - 1)
    start = centre
    for k in range(-(n // 8), n // 8 + 1):
        b = (centre + k) % n
        if f[b] > f[start]:
            start = b
    level = 0.5 * bulk

    def crossing(step):
        previous, previous_angle = f[start], angles[start]
        for k in range(1, n):
            b = (start + step * k) % n
            angle = previous_angle + step * 360.0 / n
            if f[b] < level:
                w = (previous - level) / (previous - f[b])
                return previous_angle + w * (angle - previous_angle)
            previous, previous_angle = f[b], angle
        return None
    if f[start] >= level:
        out["shoulder"], out["toe"] = crossing(+1), crossing(-1)
    # Centre of circulation: the slowest interior cell and one Newton step on v = 0.
    speed = {c: math.hypot(*(particle_velocity(maps, g, *c) or (math.inf, 0.0))) for c in cells}
    ix, iy = min(cells, key=lambda c: speed[c])  # the first of equals, as millsim
    v = particle_velocity(maps, g, ix, iy)

    def vel(i, j):
        return particle_velocity(maps, g, i, j) or (0.0, 0.0)
    dvdx = [(a - b) / (2 * g.h) for a, b in zip(vel(ix + 1, iy), vel(ix - 1, iy))]
    dvdy = [(a - b) / (2 * g.h) for a, b in zip(vel(ix, iy + 1), vel(ix, iy - 1))]
    x, y = g.centre(ix), g.centre(iy)
    det = dvdx[0] * dvdy[1] - dvdy[0] * dvdx[1]
    if det != 0.0:
        dx = -(dvdy[1] * v[0] - dvdy[0] * v[1]) / det
        dy = -(-dvdx[1] * v[0] + dvdx[0] * v[1]) / det
        if math.hypot(dx, dy) < g.h:
            x, y = x + dx, y + dy
    out["coc"] = (x, y)
    return out


# --------------------------------------------------------------------------
# The second half from the whole and the first
# --------------------------------------------------------------------------

def split(whole, first, n, n1):
    """(n W - n1 H1) / n2, or None where either is undefined."""
    if whole is None or first is None:
        return None
    return (n * whole - n1 * first) / (n - n1)


def check_same_run(first, whole):
    if first.case_text != whole.case_text:
        raise InputError(f"{first.path}/case.toml differs from {whole.path}/case.toml: expected "
                         "a copy of the same run")
    if whole.status != "complete":
        raise InputError(f"{whole.summary_file}: status = {json.dumps(whole.status)}: expected "
                         "\"complete\" (the finished run)")
    if first.status not in ("interrupted", "complete"):
        raise InputError(f"{first.summary_file}: status = {json.dumps(first.status)}: expected "
                         "\"interrupted\" (a copy taken at a --stop-at)")
    t0, t1, t = first.window[0], first.window[1], whole.window[1]
    if abs(first.window[0] - whole.window[0]) > 1e-12 * max(1.0, abs(t0)):
        raise InputError(f"{first.summary_file}: average_window_s starts at {t0}: expected "
                         f"{whole.window[0]} as in {whole.summary_file}")
    if not t0 < t1 < t:
        raise InputError(f"{first.summary_file}: average_window_s = [{t0}, {t1}]: expected the "
                         f"stop inside the whole window [{whole.window[0]}, {t}]")
    if first.has_charge and not 0 < first.samples < whole.samples:
        raise InputError(f"{first.summary_file}: average_samples = {first.samples:g}: expected "
                         f"1 to {whole.samples - 1:g} (the whole has {whole.samples:g})")


def fluid_times(first, whole):
    """The fluid's averaged time in the whole and the first half, for its maps and its torque.
    Pure VOF: both the window. The coupled models: the fluid steps (each coupling_interval DEM
    steps) that end after the window's first DEM step; the torque balance opens at the first of
    them, so it is one step shorter."""
    if not whole.has_charge:
        tw, t1 = whole.window[1] - whole.window[0], first.window[1] - first.window[0]
        return tw, t1, tw, t1
    j = whole.summary
    dt = number(j, "dem_dt_s", whole.summary_file)
    interval = round(number(j, "coupling_interval_dem_steps", whole.summary_file))
    start = round(whole.window[0] / dt)
    steps = [round(number(r.summary, "dem_steps", r.summary_file)) // interval - start // interval
             for r in (whole, first)]
    step_time = whole.fluid_dt  # the coupling interval
    return steps[0] * step_time, steps[1] * step_time, (steps[0] - 1) * step_time, \
        (steps[1] - 1) * step_time


def second_half(first, whole):
    """The second half's maps, line, shell profile and summary values."""
    g = Grid(whole.maps, whole.radius, os.path.join(whole.path, "fields", "transverse.csv"))
    Grid(first.maps, first.radius, os.path.join(first.path, "fields", "transverse.csv"))
    cells = g.n * g.n
    maps = {name: [None] * cells for name in TRANSVERSE}
    maps["x_m"], maps["y_m"] = list(whole.maps["x_m"]), list(whole.maps["y_m"])
    out = {"maps": maps, "grid": g, "velocity_cells_lost": 0}
    W, H = whole.maps, first.maps
    if whole.has_charge:
        n, n1 = whole.samples, first.samples
        out["samples"] = n - n1
        for c in range(cells):
            f2 = split(W["solid_fraction"][c], H["solid_fraction"][c], n, n1)
            maps["solid_fraction"][c] = f2
            if f2 is None or f2 <= VELOCITY_THRESHOLD:
                continue
            # Volume-weighted velocities: the sums are n * f * v. A half without a printed
            # velocity (its fraction below the threshold, or zero) hides its share: known only
            # when its fraction is zero.
            fw, f1 = W["solid_fraction"][c], H["solid_fraction"][c]
            parts = []
            for fraction, weight, vx, vy in ((fw, n, W["particle_vx_m_s"][c], W["particle_vy_m_s"][c]),
                                             (f1, n1, H["particle_vx_m_s"][c], H["particle_vy_m_s"][c])):
                if vx is None or vy is None:
                    if fraction != 0.0:
                        parts = None
                        break
                    vx = vy = 0.0
                parts.append((weight * fraction, vx, vy))
            if parts is None:
                out["velocity_cells_lost"] += 1
                continue
            (mw, vwx, vwy), (m1, v1x, v1y) = parts
            m2 = (n - n1) * f2
            maps["particle_vx_m_s"][c] = (mw * vwx - m1 * v1x) / m2
            maps["particle_vy_m_s"][c] = (mw * vwy - m1 * v1y) / m2
        shell = {"angle_deg": list(whole.shell["angle_deg"]),
                 "solid_fraction": [split(a, b, n, n1) for a, b in
                                    zip(whole.shell["solid_fraction"], first.shell["solid_fraction"])]}
        out["shell"] = shell
        out["com"] = None if whole.com is None or first.com is None else \
            tuple(split(a, b, n, n1) for a, b in zip(whole.com, first.com))
        # The charge's torque is averaged over the DEM steps after the window's start.
        tw, t1 = whole.window[1] - whole.window[0], first.window[1] - first.window[0]
        out["torque_charge"] = split(whole.torque_charge, first.torque_charge, tw, t1)
    if whole.has_fluid:
        # The fluid's maps are weighted by each fluid step's time (in the lab frame each map
        # cell's weight per unit time is fixed; turning with the mill it is not, and the split
        # is then close but not exact at the wall).
        tw, t1, torque_tw, torque_t1 = fluid_times(first, whole)
        for name in ("slurry_fraction", "fluid_vx_m_s", "fluid_vy_m_s"):
            maps[name] = [split(a, b, tw, t1) for a, b in zip(W[name], H[name])]
        out["torque_fluid"] = split(whole.torque_fluid, first.torque_fluid, torque_tw, torque_t1)
        # The slurry's centre of mass is a ratio of two time sums; pure VOF's denominator, the
        # slurry volume, is conserved, so the ratio splits by time. With particles the sum is
        # of alpha over the cells' volume, which the charge's motion changes: not derivable.
        out["slurry_com"] = None if whole.has_charge or whole.slurry_com is None or \
            first.slurry_com is None else \
            tuple(split(a, b, tw, t1) for a, b in zip(whole.slurry_com, first.slurry_com))
    return out


def line_of(maps, g, run_like):
    """The v_t file's columns for a map, as millsim writes them for the run's model."""
    if run_like["has_charge"]:
        com = run_like["com"]
        s, vt = charge_line(maps, g, com) if com else ([], [])
        fluid = [None] * len(s)
        if run_like["has_fluid"] and com:
            # millsim interpolates the fluid's line at the charge's points (the same s): a point
            # has a value where the interval ending at it (the first: starting) has both ends.
            _, fv = fluid_line(maps, g, com)
            for k in range(len(s)):
                a, b = (k - 1, k) if k > 0 else (0, 1)
                if b < len(fv) and fv[a] is not None and fv[b] is not None:
                    fluid[k] = fv[k]
        return {"s_m": s, "particle_vt_m_s": vt, "fluid_vt_m_s": fluid}
    through = run_like["slurry_com"]
    s, fv = fluid_line(maps, g, through) if through else ([], [])
    return {"s_m": s, "particle_vt_m_s": [None] * len(s), "fluid_vt_m_s": fv}


def run_like(run):
    return {"has_charge": run.has_charge, "has_fluid": run.has_fluid,
            "com": run.com if run.has_charge else None,
            "slurry_com": run.slurry_com if run.has_fluid else None}


def check_definitions(run):
    """The tool's v_t line, shoulder, toe and CoC from the run's own files must be millsim's."""
    g = Grid(run.maps, run.radius, os.path.join(run.path, "fields", "transverse.csv"))
    line = line_of(run.maps, g, run_like(run))
    file = os.path.join(run.path, "profiles", "tangential_velocity.csv")
    if len(line["s_m"]) != len(run.line["s_m"]):
        raise InputError(f"{file}: {len(run.line['s_m'])} points: the tool's line has "
                         f"{len(line['s_m'])} (its definition no longer follows millsim's)")
    for name in ("particle_vt_m_s", "fluid_vt_m_s"):
        for k, (a, b) in enumerate(zip(line[name], run.line[name])):
            scale = max(1e-3, abs(b or 0.0))
            if (a is None) != (b is None) or (a is not None and abs(a - b) > 1e-4 * scale):
                raise InputError(f"{file}:{k + 2}: {name} = {b}: the tool computes {a} from "
                                 f"{run.path}'s map (its definition no longer follows millsim's)")
    if not run.has_charge:
        return
    figures = charge_figures(run.maps, g, run.shell, run.com)
    for key, name in (("shoulder", "shoulder_angle_deg"), ("toe", "toe_angle_deg")):
        written = run.summary.get(name)
        mine = figures[key]
        if (mine is None) != (written is None) or (mine is not None and abs(mine - written) > 1e-3):
            raise InputError(f"{run.summary_file}: {name} = {written}: the tool computes {mine} "
                             "from the run's files (its definition no longer follows millsim's)")
    written = run.summary.get("centre_of_circulation_m")
    mine = figures["coc"]
    if (mine is None) != (written is None) or (
            mine is not None and math.hypot(mine[0] - written[0], mine[1] - written[1]) > 1e-5):
        raise InputError(f"{run.summary_file}: centre_of_circulation_m = {written}: the tool "
                         f"computes {mine} from the run's files (its definition no longer "
                         "follows millsim's)")


# --------------------------------------------------------------------------
# Output: the second half as a run directory
# --------------------------------------------------------------------------

def cell(v):
    return "" if v is None else f"{v:.9g}"


def write_csv(path, header, cols):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    rows = zip(*(cols[name] for name in header))
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.write(",".join(header) + "\n")
        for row in rows:
            f.write(",".join(cell(v) for v in row) + "\n")
    os.replace(path + ".tmp", path)


def write_second_half(dir_, first, whole, h2):
    g = h2["grid"]
    like = run_like(whole)
    like["com"] = h2.get("com")
    like["slurry_com"] = h2.get("slurry_com")
    line = line_of(h2["maps"], g, like)
    h2["line"] = line
    s = {"status": "second half", "model": whole.model,
         "title": f"second half of {whole.path} (window_halves.py)",
         "mill_diameter_m": 2.0 * whole.radius, "mill_speed_rad_s": whole.omega,
         "average_window_s": [first.window[1], whole.window[1]],
         "derived_from": {"whole": whole.path, "first_half": first.path}}
    torque = None
    if whole.has_charge:
        s["average_samples"] = h2["samples"]
        s["charge_centre_of_mass_m"] = h2["com"]
        figures = charge_figures(h2["maps"], g, h2["shell"], h2["com"])
        h2["figures"] = figures
        s["bulk_solid_fraction"] = figures["bulk"]
        s["shoulder_angle_deg"], s["toe_angle_deg"] = figures["shoulder"], figures["toe"]
        s["centre_of_circulation_m"] = figures["coc"]
        torque = h2["torque_charge"]
        write_csv(os.path.join(dir_, "profiles", "shell_solid_fraction.csv"), SHELL, h2["shell"])
    if whole.has_fluid:
        s["slurry_centre_of_mass_m"] = h2["slurry_com"]
        s["torque_fluid_Nm"] = h2["torque_fluid"]
        if whole.has_charge:
            s["torque_charge_Nm"] = torque
        torque = h2["torque_fluid"] if torque is None or h2["torque_fluid"] is None \
            else torque + h2["torque_fluid"]
        if not whole.has_charge:
            torque = h2["torque_fluid"]
    s["torque_Nm"] = torque
    s["power_W"] = None if torque is None else torque * whole.omega
    h2["summary"] = s
    write_csv(os.path.join(dir_, "fields", "transverse.csv"), TRANSVERSE, h2["maps"])
    write_csv(os.path.join(dir_, "profiles", "tangential_velocity.csv"), TANGENTIAL, line)
    with open(os.path.join(dir_, "summary.json.tmp"), "w", encoding="utf-8") as f:
        json.dump(s, f, indent=2)
        f.write("\n")
    os.replace(os.path.join(dir_, "summary.json.tmp"), os.path.join(dir_, "summary.json"))


# --------------------------------------------------------------------------
# RMS differences: `millsim compare`'s, with one run's files as the reference
# --------------------------------------------------------------------------

QUANTITIES = [("transverse", "solid_fraction", "solid fraction", "-"),
              ("transverse", "particle_v_m_s", "particle velocity", "m/s"),
              ("transverse", "slurry_fraction", "slurry fraction", "-"),
              ("transverse", "fluid_v_m_s", "fluid velocity", "m/s"),
              ("tangential", "particle_vt_m_s", "particle v_t line", "m/s"),
              ("tangential", "fluid_vt_m_s", "fluid v_t line", "m/s")]


def compare(millsim, reference_dir, run_dirs):
    """{run_dir: {quantity: (rms, points)}} from `millsim compare` against reference_dir."""
    work = tempfile.mkdtemp(prefix="window_halves.")
    try:
        out = os.path.join(work, "comparison")
        command = [millsim, "compare", *run_dirs, "--out", out, "--quiet",
                   "--reference", "transverse=" + os.path.join(reference_dir, "fields",
                                                                "transverse.csv"),
                   "--reference", "tangential=" + os.path.join(reference_dir, "profiles",
                                                                "tangential_velocity.csv")]
        done = subprocess.run(command, capture_output=True, text=True,
                              env=dict(os.environ, MPLBACKEND="Agg"))
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
            raise InputError(f"{millsim} compare: {last}")
        with open(os.path.join(out, "comparison.csv"), newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    result = {}
    for run_dir, row in zip(run_dirs, rows):
        values = {}
        for kind, quantity, _, _ in QUANTITIES:
            rms = row.get(f"rms_{kind}_{quantity}")
            if rms:
                values[quantity] = (float(rms), int(row[f"points_{kind}_{quantity}"]))
        result[run_dir] = values
    return result


def summary_figures(summary):
    coc = summary.get("centre_of_circulation_m")
    return {"power_W": summary.get("power_W"), "shoulder": summary.get("shoulder_angle_deg"),
            "toe": summary.get("toe_angle_deg"), "coc": coc}


def fmt(v, digits=4):
    return "-" if v is None else f"{v:.{digits}g}"


def report(first, whole, h2, window_rms, models, model_rms):
    lines = []
    t0, tm, t1 = whole.window[0], first.window[1], whole.window[1]
    lines.append(f"# Averaging window of `{whole.path}` ({whole.model})\n")
    lines.append(f"Window [{t0:.4g}, {t1:.4g}] s split at {tm:.4g} s: first half "
                 f"`{first.path}`" + (f", {first.samples:.0f} samples" if whole.has_charge else "")
                 + f"; second half derived exactly"
                 + (f", {h2['samples']:.0f} samples" if whole.has_charge else "") + ".\n")
    names = [label for label, _ in models]
    lines.append("RMS differences (`millsim compare`'s, over the points both define; [points]):\n")
    header = "| quantity | H1 vs H2 |" + "".join(f" {a} vs {b} |" for a, b in model_pairs(names))
    lines.append(header)
    lines.append("|---|---:|" + "---:|" * len(model_pairs(names)))
    for kind, quantity, label, unit in QUANTITIES:
        if quantity not in window_rms:
            continue
        row = f"| {label} ({unit}) | {fmt(window_rms[quantity][0])} [{window_rms[quantity][1]}] |"
        for a, b in model_pairs(names):
            v = model_rms.get((a, b), {}).get(quantity)
            row += f" {fmt(v[0]) if v else '-'}{f' [{v[1]}]' if v else ''} |"
        lines.append(row)
    lines.append("")
    lines.append("| | first half H1 | second half H2 | whole W |" + "".join(f" {a} |" for a in names))
    lines.append("|---|---:|---:|---:|" + "---:|" * len(names))
    figs = [summary_figures(first.summary), summary_figures(h2["summary"]),
            summary_figures(whole.summary)] + [summary_figures(m.summary) for _, m in models]
    for key, label in (("power_W", "power (W)"), ("shoulder", "shoulder (deg)"),
                       ("toe", "toe (deg)")):
        lines.append(f"| {label} | " + " | ".join(fmt(f[key]) for f in figs) + " |")
    lines.append("| centre of circulation (mm) | " + " | ".join(
        "-" if f["coc"] is None else f"({1e3 * f['coc'][0]:.1f}, {1e3 * f['coc'][1]:.1f})"
        for f in figs) + " |")
    if h2.get("velocity_cells_lost"):
        lines.append(f"\n{h2['velocity_cells_lost']} map cells have no second-half velocity: a "
                     "half's velocity there was below the printed threshold.")
    return "\n".join(lines) + "\n"


def model_pairs(names):
    return [(names[i], names[j]) for i in range(len(names)) for j in range(i + 1, len(names))]


# --------------------------------------------------------------------------
# Figure
# --------------------------------------------------------------------------

def figure(path, first, whole, h2, window_rms, model_rms):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError as e:
        raise InputError(f"--png {path}: cannot import {e.name} (Debian: apt install "
                         "python3-matplotlib)") from None
    g = h2["grid"]
    panels = []
    if whole.has_charge:
        panels.append(("solid_fraction", "solid fraction H1 - H2"))
    if whole.has_fluid:
        panels.append(("slurry_fraction", "slurry fraction H1 - H2"))
    bars = [(label, unit, quantity) for _, quantity, label, unit in QUANTITIES
            if quantity in window_rms] if model_rms else []
    count = len(panels) + 1 + (1 if bars else 0)
    fig, axes = plt.subplots(1, count, figsize=(3.4 * count, 3.2))
    extent = [-g.radius, g.radius, -g.radius, g.radius]
    for ax, (name, title) in zip(axes, panels):
        d = np.array([np.nan if a is None or b is None else a - b
                      for a, b in zip(first.maps[name], h2["maps"][name])]).reshape(g.n, g.n)
        limit = np.nanmax(np.abs(d)) if np.isfinite(d).any() else 1.0
        im = ax.imshow(d, origin="lower", extent=extent, cmap="RdBu_r", vmin=-limit, vmax=limit)
        ax.add_patch(plt.Circle((0, 0), g.radius, fill=False, lw=0.8))
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)", fontsize=8)
        fig.colorbar(im, ax=ax, shrink=0.8)
    if bars:
        # The RMS differences side by side: the halves against each pair of models.
        ax = axes[-1]
        series = [("H1 vs H2", window_rms)] + [(f"{a} vs {b}", v) for (a, b), v in
                                               model_rms.items()]
        width = 0.8 / len(series)
        for k, (name, values) in enumerate(series):
            heights = [values.get(q, (np.nan,))[0] for _, _, q in bars]
            ax.bar(np.arange(len(bars)) + (k - 0.5 * (len(series) - 1)) * width, heights,
                   width, label=name, color="k" if k == 0 else None)
        ax.set_xticks(np.arange(len(bars)))
        ax.set_xticklabels([label.replace(" ", "\n") + f"\n({unit})" for label, unit, _ in bars],
                           fontsize=7)
        ax.set_ylabel("RMS difference", fontsize=8)
        ax.set_title("halves against models", fontsize=9)
        ax.legend(fontsize=6)
    ax = axes[len(panels)]
    column = "particle_vt_m_s" if whole.has_charge else "fluid_vt_m_s"
    for label, line, style in (("H1", first.line, "-"), ("H2", h2["line"], "--"),
                               ("whole", whole.line, ":")):
        s = np.array(line["s_m"], dtype=float)
        v = np.array([np.nan if x is None else x for x in line[column]], dtype=float)
        ax.plot(s, v, style, label=label, lw=1.2)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("s (m)", fontsize=8)
    ax.set_ylabel(column, fontsize=8)
    ax.set_title("v_t line", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=150)
    os.replace(path + ".tmp.png", path)
    plt.close(fig)


# --------------------------------------------------------------------------

def default_millsim():
    here = os.path.dirname(os.path.abspath(__file__))
    return os.environ.get("MILLSIM", os.path.join(os.path.dirname(here), "build", "millsim"))


def main():
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("first_half", help="copy of the run directory taken at the stop")
    p.add_argument("whole", help="the finished run directory")
    p.add_argument("--second-half", help="write the derived second half here "
                   "(default: WHOLE/../second-half)")
    p.add_argument("--model", action="append", default=[], metavar="LABEL=RUN_DIR",
                   help="a run of another model on the same grid (repeatable)")
    p.add_argument("--out", help="the markdown report (default: stdout)")
    p.add_argument("--png", help="figure: the maps of H1 - H2 and the v_t lines")
    p.add_argument("--millsim", default=default_millsim(),
                   help="the millsim binary for `millsim compare` (default: $MILLSIM or "
                   "build/millsim)")
    a = p.parse_args()
    try:
        if not os.access(a.millsim, os.X_OK):
            raise InputError(f"--millsim {a.millsim}: not an executable (set --millsim or "
                             "$MILLSIM)")
        first, whole = Run(a.first_half), Run(a.whole)
        check_same_run(first, whole)
        for run in (first, whole):
            check_definitions(run)
        models = []
        for arg in a.model:
            label, eq, path = arg.partition("=")
            if not eq or not label or not path:
                raise InputError(f"--model {arg}: expected LABEL=RUN_DIR")
            models.append((label, Run(path)))
        h2 = second_half(first, whole)
        out_dir = a.second_half or os.path.join(os.path.dirname(os.path.abspath(whole.path)),
                                                "second-half")
        if os.path.abspath(out_dir) in (os.path.abspath(first.path), os.path.abspath(whole.path)):
            raise InputError(f"--second-half {out_dir}: would overwrite an input run")
        write_second_half(out_dir, first, whole, h2)
        window_rms = compare(a.millsim, first.path, [out_dir])[out_dir]
        model_rms = {}
        for i, (label, run) in enumerate(models):
            others = models[i + 1:]
            if not others:
                break
            rms = compare(a.millsim, run.path, [m.path for _, m in others])
            for other_label, other in others:
                model_rms[(label, other_label)] = rms[other.path]
        text = report(first, whole, h2, window_rms, models, model_rms)
        if a.png:
            figure(a.png, first, whole, h2, window_rms, model_rms)
    except InputError as e:
        fail(str(e))
    if a.out:
        with open(a.out + ".tmp", "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(a.out + ".tmp", a.out)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
