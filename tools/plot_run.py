#!/usr/bin/python3
"""Make PNG figures from the output files of one millsim run.

Usage:  tools/plot_run.py RUN_DIR

Reads (all relative to RUN_DIR):
  fields/transverse.csv            required: solid/slurry fraction + velocity maps
  summary.json                     optional: mill size, markers, titles
  profiles/tangential_velocity.csv optional
  spectra/collision_energy.csv     optional
  profiles/shell_solid_fraction.csv optional
  profiles/lifter_wear_profile.csv optional (runs with [wear]): lifter_wear_profile.png

Writes RUN_DIR/plots/*.png (150 dpi) and prints one line per figure written.
Empty CSV cells mean "undefined" and are read as NaN; missing columns are
treated as all-NaN; null summary values make the matching overlay disappear.

Exit status: 0 if the solid-fraction or the slurry-fraction map was drawn, 1 otherwise
(with a one-line message naming the file that is missing or unusable).

Geometry conventions: the mill axis is at (0, 0).  Angles are measured at the
mill axis from the downward vertical, positive counter-clockwise seen from +z
towards +x, so a shell point at angle phi is (R sin phi, -R cos phi).
"""

import csv
import json
import math
import os
import sys
import tempfile

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.patheffects as pe  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.ticker import MultipleLocator  # noqa: E402
from mpl_toolkits.axes_grid1 import make_axes_locatable  # noqa: E402

PROG = "plot_run.py"
DPI = 150
N_ARROWS = 20           # about N_ARROWS x N_ARROWS arrows on the maps
ARROW_MIN_FRACTION = 0.05

STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.2,
    "savefig.dpi": DPI,
}

# Markers and line styles shared between the maps.
HALO = [pe.withStroke(linewidth=2.6, foreground="white")]


def warn(msg):
    print("%s: %s" % (PROG, msg), file=sys.stderr)


class Unusable(Exception):
    """A file is present but holds nothing that can be plotted."""


# --------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------

def _to_float(cell):
    cell = cell.strip()
    if not cell:
        return math.nan
    try:
        v = float(cell)
    except ValueError:
        return math.nan
    return v if math.isfinite(v) else math.nan


class Table:
    """Columns of a CSV file as float arrays; absent columns read as NaN."""

    def __init__(self, names, rows):
        self.names = names
        self.n = len(rows)
        self._cols = {}
        for j, name in enumerate(names):
            self._cols[name] = np.array(
                [r[j] if j < len(r) else math.nan for r in rows], dtype=float)

    def __contains__(self, name):
        return name in self._cols

    def col(self, name):
        if name in self._cols:
            return self._cols[name]
        return np.full(self.n, math.nan)

    def has_values(self, name):
        return bool(np.isfinite(self.col(name)).any())


def read_csv(path):
    """Return a Table, or None if the file does not exist."""
    if not os.path.isfile(path):
        return None
    with open(path, newline="", encoding="utf-8-sig") as f:
        lines = (ln for ln in f if ln.strip() and not ln.lstrip().startswith("#"))
        reader = csv.reader(lines)
        header = next(reader, None)
        if header is None:
            return Table([], [])
        names = [h.strip() for h in header]
        rows = [[_to_float(c) for c in r] for r in reader if r]
    return Table(names, rows)


def read_summary(path):
    """Return (dict, note); note explains why the summary is empty, or None."""
    if not os.path.isfile(path):
        return {}, "no %s; drawing without mill geometry and markers" % path
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        return {}, "cannot read %s (%s); ignoring it" % (path, e)
    if not isinstance(data, dict):
        return {}, "%s is not a JSON object; ignoring it" % path
    return data, None


def s_num(summary, key):
    v = summary.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def s_pair(summary, key):
    v = summary.get(key)
    if not isinstance(v, (list, tuple)) or len(v) < 2:
        return None
    out = []
    for e in v[:2]:
        if isinstance(e, bool) or not isinstance(e, (int, float)):
            return None
        e = float(e)
        if not math.isfinite(e):
            return None
        out.append(e)
    return tuple(out)


def title_suffix(summary):
    parts = []
    model = summary.get("model")
    if isinstance(model, str) and model.strip():
        parts.append(model.strip())
    elif isinstance(model, (int, float)) and not isinstance(model, bool):
        parts.append(str(model))
    win = s_pair(summary, "average_window_s")
    if win is not None:
        parts.append("average %s\u2013%s s" % (_fmt(win[0]), _fmt(win[1])))
    return (" \u2014 " + ", ".join(parts)) if parts else ""


def _fmt(v):
    return ("%.3f" % v).rstrip("0").rstrip(".") if abs(v) < 1e5 else "%g" % v


# --------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------

_UMASK = os.umask(0)
os.umask(_UMASK)


def save(fig, path):
    """Write fig to a temporary file next to path, then rename it into place."""
    d = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".",
                               suffix=".tmp", dir=d)
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format="png", dpi=DPI, bbox_inches="tight",
                        pad_inches=0.05)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    finally:
        plt.close(fig)
    print("wrote %s" % path)


# --------------------------------------------------------------------------
# Grid reconstruction
# --------------------------------------------------------------------------

def _axis_values(v):
    """Sorted distinct coordinate values, merging round-off duplicates and
    filling in rows/columns that are missing from a regular grid."""
    v = np.sort(v[np.isfinite(v)])
    if v.size == 0:
        return v
    span = v[-1] - v[0]
    tol = 1e-6 * span if span > 0 else 0.0
    groups = np.split(v, np.nonzero(np.diff(v) > tol)[0] + 1)
    u = np.array([g.mean() for g in groups])
    if u.size < 3:
        return u
    h = np.diff(u).min()
    n = int(round((u[-1] - u[0]) / h)) + 1
    if n <= 4 * u.size:
        reg = u[0] + h * np.arange(n)
        idx = np.clip(np.searchsorted(reg, u), 0, n - 1)
        lo = np.clip(idx - 1, 0, n - 1)
        near = np.minimum(np.abs(reg[idx] - u), np.abs(reg[lo] - u))
        if np.all(near <= 1e-3 * h):
            return reg
    return u


def _nearest_index(axis, v):
    i = np.clip(np.searchsorted(axis, v), 1, max(axis.size - 1, 1))
    if axis.size == 1:
        return np.zeros(v.shape, dtype=int)
    left = axis[i - 1]
    right = axis[i]
    return np.where(np.abs(v - left) <= np.abs(v - right), i - 1, i)


def _edges(c, fallback_width):
    if c.size == 1:
        return np.array([c[0] - fallback_width / 2, c[0] + fallback_width / 2])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


class Grid:
    def __init__(self, table, path):
        x = table.col("x_m")
        y = table.col("y_m")
        ok = np.isfinite(x) & np.isfinite(y)
        if "x_m" not in table or "y_m" not in table:
            raise Unusable("%s: needs x_m and y_m columns" % path)
        if not ok.any():
            raise Unusable("%s: no data rows" % path)
        self.xc = _axis_values(x[ok])
        self.yc = _axis_values(y[ok])
        self._ix = _nearest_index(self.xc, x[ok])
        self._iy = _nearest_index(self.yc, y[ok])
        self._ok = ok
        self._table = table
        hx = np.diff(self.xc).min() if self.xc.size > 1 else None
        hy = np.diff(self.yc).min() if self.yc.size > 1 else None
        self.h = hx or hy or 1.0
        self.xe = _edges(self.xc, hy or self.h)
        self.ye = _edges(self.yc, hx or self.h)

    def field(self, name):
        """2-D array [iy, ix] of a column; cells without a value are NaN."""
        out = np.full((self.yc.size, self.xc.size), math.nan)
        out[self._iy, self._ix] = self._table.col(name)[self._ok]
        return out

    def extent_radius(self):
        return max(abs(self.xe[0]), abs(self.xe[-1]),
                   abs(self.ye[0]), abs(self.ye[-1]))


# --------------------------------------------------------------------------
# Maps
# --------------------------------------------------------------------------

def _nice_floor(v):
    if not (v > 0 and math.isfinite(v)):
        return None
    e = 10 ** math.floor(math.log10(v))
    for m in (5, 2, 1):
        if m * e <= v:
            return m * e
    return e


def _draw_arrows(ax, grid, frac, vx, vy, ax_key_label):
    stride_x = max(1, int(round(grid.xc.size / N_ARROWS)))
    stride_y = max(1, int(round(grid.yc.size / N_ARROWS)))
    ix = np.arange(stride_x // 2, grid.xc.size, stride_x)
    iy = np.arange(stride_y // 2, grid.yc.size, stride_y)
    f = frac[np.ix_(iy, ix)]
    u = vx[np.ix_(iy, ix)]
    v = vy[np.ix_(iy, ix)]
    X, Y = np.meshgrid(grid.xc[ix], grid.yc[iy])
    m = np.isfinite(f) & (f > ARROW_MIN_FRACTION) & np.isfinite(u) & np.isfinite(v)
    if not m.any():
        return False
    speed = np.hypot(u[m], v[m])
    ref = _nice_floor(np.percentile(speed, 90)) or _nice_floor(speed.max())
    if ref is None:
        return False
    spacing = grid.h * min(stride_x, stride_y)
    scale = ref / (0.9 * spacing)          # data units: ref m/s -> 0.9 spacing
    q = ax.quiver(X[m], Y[m], u[m], v[m], angles="xy", scale_units="xy",
                  scale=scale, color="white", edgecolor="black", linewidth=0.4,
                  width=0.0045, headwidth=3.5, headlength=4, headaxislength=3.5,
                  pivot="middle", zorder=4)
    ax.quiverkey(q, 0.86, 0.955, ref, "%s = %g m/s" % (ax_key_label, ref),
                 labelpos="W", coordinates="axes", fontproperties={"size": 8})
    return True


def _shell_point(R, phi_deg):
    p = math.radians(phi_deg)
    return R * math.sin(p), -R * math.cos(p)


def _draw_overlays(ax, summary, R_known, R):
    """Mill circle, markers, tangential line, shoulder and toe."""
    if R_known:
        ax.add_patch(Circle((0, 0), R, fill=False, lw=1.2, ec="black",
                            zorder=5, label="mill shell"))
    ax.plot([0], [0], marker="+", ms=7, mew=1.0, color="black", ls="none",
            zorder=6, label="mill axis")

    com = s_pair(summary, "charge_centre_of_mass_m")
    if com is not None:
        r = math.hypot(*com)
        if r > 0:
            ux, uy = com[0] / r, com[1] / r
            ax.plot([R * ux, -R * ux], [R * uy, -R * uy], ls="--", lw=1.1,
                    color="black", path_effects=HALO, zorder=5,
                    label="tangential-velocity line")
            ax.annotate("s = 0", (R * ux, R * uy), xytext=(6 * ux, 6 * uy),
                        textcoords="offset points", fontsize=7, zorder=7,
                        ha="left" if ux > 0.4 else ("right" if ux < -0.4
                                                     else "center"),
                        va="bottom" if uy > 0.4 else ("top" if uy < -0.4
                                                       else "center"))

    for key, name, ls in (("shoulder_angle_deg", "shoulder", "^"),
                          ("toe_angle_deg", "toe", "v")):
        phi = s_num(summary, key)
        if phi is None:
            continue
        px, py = _shell_point(R, phi)
        ax.plot([px], [py], marker=ls, ms=8, mfc="#d95f02", mec="black",
                mew=0.8, ls="none", zorder=8,
                label="%s (%.1f\u00b0)" % (name, phi))
        # label just inside the shell, so that it can never be clipped
        tx, ty = _shell_point(0.84 * R, phi)
        ax.text(tx, ty, name, fontsize=8, zorder=8, ha="center", va="center",
                path_effects=HALO)

    cc = s_pair(summary, "centre_of_circulation_m")
    if cc is not None:
        ax.plot([cc[0]], [cc[1]], marker="X", ms=9, mfc="#e7298a", mec="white",
                mew=0.9, ls="none", zorder=9, label="centre of circulation")
    if com is not None:
        ax.plot([com[0]], [com[1]], marker="o", ms=7, mfc="#ffd92f",
                mec="black", mew=0.9, ls="none", zorder=9,
                label="charge centre of mass")


def draw_map(grid, summary, out_path, frac_col, vx_col, vy_col, *, label,
             title, cmap, default_vmax, key_label, arrow_mask_col=None):
    frac = grid.field(frac_col)
    vx = grid.field(vx_col)
    vy = grid.field(vy_col)

    D = s_num(summary, "mill_diameter_m")
    R_known = D is not None and D > 0
    R = D / 2 if R_known else grid.extent_radius()

    fmax = np.nanmax(frac) if np.isfinite(frac).any() else 0.0
    vmax = default_vmax
    if fmax > vmax:
        vmax = math.ceil(fmax * 20) / 20
    fmin = np.nanmin(frac) if np.isfinite(frac).any() else 0.0
    extend = "min" if fmin < 0 else "neither"

    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(5.0, 5.6))
        cm = plt.get_cmap(cmap).copy()
        cm.set_bad((1, 1, 1, 0))
        mesh = ax.pcolormesh(grid.xe, grid.ye, np.ma.masked_invalid(frac),
                             cmap=cm, vmin=0.0, vmax=vmax, shading="flat",
                             rasterized=True, zorder=1)
        mask_field = frac if arrow_mask_col is None else grid.field(arrow_mask_col)
        _draw_arrows(ax, grid, mask_field, vx, vy, key_label)
        _draw_overlays(ax, summary, R_known, R)

        L = max(1.2 * R, grid.extent_radius())
        ax.set_xlim(-L, L)
        ax.set_ylim(-L, L)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(title + title_suffix(summary), loc="left")

        div = make_axes_locatable(ax)
        cax = div.append_axes("right", size="4%", pad=0.08)
        cb = fig.colorbar(mesh, cax=cax, extend=extend)
        cb.set_label(label)
        cb.ax.tick_params(direction="in")

        handles, labels = ax.get_legend_handles_labels()
        if handles:
            ax.legend(handles, labels, loc="upper center",
                      bbox_to_anchor=(0.5, -0.11), ncol=2, frameon=False,
                      handlelength=1.8, columnspacing=1.2)
        save(fig, out_path)


# --------------------------------------------------------------------------
# Line plots
# --------------------------------------------------------------------------

def plot_tangential(table, summary, out_path):
    s = table.col("s_m")
    vp = table.col("particle_vt_m_s")
    vf = table.col("fluid_vt_m_s")
    order = np.argsort(np.where(np.isfinite(s), s, np.inf), kind="stable")
    s, vp, vf = s[order], vp[order], vf[order]
    ok = np.isfinite(s)
    has_p = bool(np.isfinite(vp[ok]).any())
    has_f = bool(np.isfinite(vf[ok]).any())
    if not (has_p or has_f):
        raise Unusable("no finite s_m / tangential velocity values")
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(4.6, 3.4))
        ax.axhline(0.0, color="0.5", lw=0.8, zorder=1)
        if has_p:
            ax.plot(s[ok], vp[ok], "-o", ms=2.8, color="#1b9e77",
                    label="particles", zorder=3)
        if has_f:
            ax.plot(s[ok], vf[ok], "--s", ms=2.5, color="#7570b3",
                    label="fluid (slurry)", zorder=2)
        D = s_num(summary, "mill_diameter_m")
        if D is not None and D > 0:
            ax.set_xlim(0, D)
        ax.set_xlabel("distance from shell along the line, s (m)")
        ax.set_ylabel("tangential velocity (m/s)")
        ax.set_title("Tangential velocity" + title_suffix(summary), loc="left")
        ax.legend(frameon=False)
        save(fig, out_path)


def plot_spectrum(table, summary, out_path):
    lo = table.col("energy_low_J")
    hi = table.col("energy_high_J")
    ok = np.isfinite(lo) & np.isfinite(hi) & (lo > 0) & (hi > lo)
    if not ok.any():
        raise Unusable("no valid energy bins")
    idx = np.nonzero(ok)[0]
    idx = idx[np.argsort(lo[idx], kind="stable")]
    lo, hi = lo[idx], hi[idx]

    series = []
    for col, name, color, ls in (
            ("particle_particle_per_s", "particle\u2013particle", "#d95f02", "-"),
            ("particle_wall_per_s", "particle\u2013wall", "#1f78b4", "--")):
        r = table.col(col)[idx]
        if np.isfinite(r).any() and np.nanmax(r) > 0:
            series.append((name, color, ls, r))
    if not series:
        raise Unusable("no positive collision rates")

    with plt.rc_context(STYLE):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(8.0, 3.4), sharex=True)
        for name, color, ls, r in series:
            # per-bin rate as a step curve over the bin edges
            xs = np.column_stack([lo, hi]).ravel()
            ys = np.repeat(np.where(r > 0, r, np.nan), 2)
            a1.plot(xs, ys, ls=ls, color=color, label=name)
            # cumulative rate of impacts with energy > E (at each bin's lower edge)
            cum = np.nancumsum(np.where(r > 0, r, 0.0)[::-1])[::-1]
            a2.plot(lo, np.where(cum > 0, cum, np.nan), ls=ls, marker="o",
                    ms=2.5, color=color, label=name)
        for a in (a1, a2):
            a.set_xscale("log")
            a.set_yscale("log")
            a.set_xlabel("collision energy, E (J)")
            a.legend(frameon=False)
        a1.set_ylabel(r"collisions per second in bin (s$^{-1}$)")
        a2.set_ylabel(r"collisions per second with energy > E (s$^{-1}$)")
        a1.set_title("(a) per energy bin", loc="left")
        a2.set_title("(b) cumulative", loc="left")
        fig.suptitle("Collision energy spectrum" + title_suffix(summary),
                     x=0.01, ha="left", fontsize=9)
        fig.tight_layout()
        save(fig, out_path)


def _wrap(angle, lo_data, hi_data):
    """Bring angle into the range used by the profile data."""
    if lo_data >= 0:
        a = angle % 360.0
    else:
        a = (angle + 180.0) % 360.0 - 180.0
    # prefer the representation that falls inside the data range
    for cand in (a, a - 360.0, a + 360.0):
        if lo_data - 1e-9 <= cand <= hi_data + 1e-9:
            return cand
    return a


def plot_shell(table, summary, out_path):
    a = table.col("angle_deg")
    f = table.col("solid_fraction")
    ok = np.isfinite(a)
    if not (ok & np.isfinite(f)).any():
        raise Unusable("no finite angle_deg / solid_fraction values")
    a, f = a[ok], f[ok]
    order = np.argsort(a, kind="stable")
    a, f = a[order], f[order]
    amin, amax = a.min(), a.max()

    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(5.2, 3.4))
        ax.plot(a, f, "-", color="#1b9e77", label="solid fraction at shell",
                zorder=3)
        for key, name, color, ls in (("shoulder_angle_deg", "shoulder", "#d95f02", "--"),
                                     ("toe_angle_deg", "toe", "#7570b3", "-.")):
            phi = s_num(summary, key)
            if phi is None:
                continue
            x = _wrap(phi, amin, amax)
            ax.axvline(x, color=color, ls=ls, lw=1.0, zorder=2,
                       label="%s (%.1f\u00b0)" % (name, phi))
        bulk = s_num(summary, "bulk_solid_fraction")
        if bulk is not None:
            ax.axhline(0.5 * bulk, color="0.35", ls=":", lw=1.0, zorder=2,
                       label="\u00bd bulk solid fraction (%.3g)" % (0.5 * bulk))
        if amax - amin >= 180:
            ax.xaxis.set_major_locator(MultipleLocator(45))
        ax.set_xlim(amin, amax) if amax > amin else None
        fmax = np.nanmax(f)
        ax.set_ylim(0, max(0.7, 1.05 * fmax) if np.isfinite(fmax) else 0.7)
        ax.set_xlabel("angle from downward vertical, counter-clockwise (\u00b0)")
        ax.set_ylabel("solid fraction near shell (\u2013)")
        suffix = title_suffix(summary)
        ax.set_title("Solid fraction within two particle diameters of the shell"
                     + ("\n" + suffix[3:] if suffix else ""), loc="left")
        ax.legend(frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.16),
                  ncol=2, columnspacing=1.5)
        save(fig, out_path)


def plot_wear_profile(path, summary, out_path):
    """Wear depth rate against the height above the shell on the lifters' faces."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    lines = {}
    for r in rows:
        try:
            h = float(r["height_m"]) * 1e3
            d = float(r["wear_depth_rate_mm_per_1000h"])
        except (KeyError, ValueError):
            continue
        lines.setdefault((r.get("part", "?"), r.get("face", "?")), []).append((h, d))
    if not lines:
        raise Unusable("no profile rows")
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(5.2, 3.4))
        for (part, face), pts in sorted(lines.items()):
            pts.sort()
            ax.plot([p[1] for p in pts], [p[0] for p in pts],
                    "-o" if face == "leading" else "--s", ms=3,
                    label="%s, %s face" % (part, face))
        ax.set_xlabel("wear depth rate (mm per 1000 h)")
        ax.set_ylabel("height above the shell (mm)")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_title("Lifter face wear" + title_suffix(summary), loc="left")
        ax.legend(frameon=False)
        save(fig, out_path)


# --------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------

def _optional(name, path, fn, summary, out_path):
    """Run an optional figure; report (on stderr) why it was skipped."""
    try:
        table = read_csv(path)
        if table is None:
            warn("skipping %s: no %s" % (os.path.basename(out_path), path))
            return
        if table.n == 0:
            warn("skipping %s: %s has no data rows" % (os.path.basename(out_path), path))
            return
        fn(table, summary, out_path)
    except Unusable as e:
        warn("skipping %s: %s: %s" % (os.path.basename(out_path), path, e))
    except Exception as e:  # one bad optional file must not stop the others
        warn("skipping %s: %s: %s: %s" % (os.path.basename(out_path), path,
                                          type(e).__name__, e))


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        print("usage: %s RUN_DIR" % PROG, file=sys.stderr)
        return 2
    run = argv[1]
    if not os.path.isdir(run):
        print("%s: run directory not found: %s" % (PROG, run), file=sys.stderr)
        return 1

    tpath = os.path.join(run, "fields", "transverse.csv")
    if not os.path.isfile(tpath):
        print("%s: missing file %s" % (PROG, tpath), file=sys.stderr)
        return 1

    plots = os.path.join(run, "plots")
    try:
        table = read_csv(tpath)
        if not table.names:
            raise Unusable("%s: file is empty" % tpath)
        grid = Grid(table, tpath)
        if not table.has_values("solid_fraction") and not table.has_values("slurry_fraction"):
            raise Unusable("%s: no solid_fraction or slurry_fraction values" % tpath)
        summary, note = read_summary(os.path.join(run, "summary.json"))
        if note:
            warn(note)
        os.makedirs(plots, exist_ok=True)
        if table.has_values("solid_fraction"):
            draw_map(grid, summary, os.path.join(plots, "solid_fraction_map.png"),
                     "solid_fraction", "particle_vx_m_s", "particle_vy_m_s",
                     label="solid fraction (\u2013)", title="Solid fraction",
                     cmap="YlGnBu", default_vmax=0.65, key_label="particles")
    except Unusable as e:
        print("%s: cannot draw map: %s" % (PROG, e), file=sys.stderr)
        return 1
    except Exception as e:
        print("%s: cannot draw map from %s: %s: %s"
              % (PROG, tpath, type(e).__name__, e), file=sys.stderr)
        return 1

    try:
        if table.has_values("slurry_fraction"):
            draw_map(grid, summary, os.path.join(plots, "slurry_fraction_map.png"),
                     "slurry_fraction", "fluid_vx_m_s", "fluid_vy_m_s",
                     label="slurry fraction (\u2013)", title="Slurry fraction",
                     cmap="Blues", default_vmax=1.0, key_label="fluid")
        else:
            warn("skipping slurry_fraction_map.png: no slurry_fraction values in %s"
                 % tpath)
    except Exception as e:
        warn("skipping slurry_fraction_map.png: %s: %s" % (type(e).__name__, e))

    _optional("tangential", os.path.join(run, "profiles", "tangential_velocity.csv"),
              plot_tangential, summary, os.path.join(plots, "tangential_velocity.png"))
    # The charge's figures; a fluid-only run (model "vof") has none and is not warned about.
    if summary.get("model") != "vof":
        _optional("spectrum", os.path.join(run, "spectra", "collision_energy.csv"),
                  plot_spectrum, summary,
                  os.path.join(plots, "collision_energy_spectrum.png"))
        _optional("shell", os.path.join(run, "profiles", "shell_solid_fraction.csv"),
                  plot_shell, summary, os.path.join(plots, "shell_solid_fraction.png"))
    wear = os.path.join(run, "profiles", "lifter_wear_profile.csv")
    if os.path.isfile(wear):  # only runs with [wear] have it
        try:
            plot_wear_profile(wear, summary, os.path.join(plots, "lifter_wear_profile.png"))
        except Exception as e:
            warn("skipping lifter_wear_profile.png: %s: %s: %s" % (wear, type(e).__name__, e))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
