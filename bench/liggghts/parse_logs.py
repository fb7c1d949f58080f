#!/usr/bin/python3
"""Summarise LIGGGHTS benchmark stdout files written by run.sh (standard library only).

Usage: /usr/bin/python3 parse_logs.py OUTDIR   -> markdown on stdout
For every *.out file, the run segment following "MILLSIM_PHASE rotate" is the measured
segment: particle-steps/s = atoms * steps / LIGGGHTS "Loop time". The timing breakdown
(Pair/Neigh/Comm/Outpt/Other) of that segment is reported; in LIGGGHTS 3.8 "Other"
contains all fixes (mesh walls, move/mesh, integration, gravity).
"""
import glob
import os
import re
import statistics
import sys

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
PART = re.compile(r"^(Pair|Neigh|Comm|Outpt|Other)\s+time \(%\) = ([0-9.eE+-]+) \(([0-9.eE+-]+)\)")


def parse(path):
    phase, runs, cur = None, [], None
    thermo_rows, in_thermo = [], False
    wall = None
    extra = {}
    for line in open(path, errors="replace"):
        if line.startswith("MILLSIM_PHASE"):
            phase = line.split()[1]
        m = LOOP.search(line)
        if m:
            in_thermo = False
            cur = dict(phase=phase, loop=float(m.group(1)), np=int(m.group(2)),
                       steps=int(m.group(3)), atoms=int(m.group(4)), parts={},
                       thermo=thermo_rows)
            runs.append(cur)
            thermo_rows = []
            continue
        m = PART.match(line)
        if m and cur is not None:
            cur["parts"][m.group(1)] = float(m.group(3))
        if line.split()[:1] == ["Step"]:
            in_thermo, thermo_rows = True, []
            continue
        if in_thermo:
            f = line.split()
            if len(f) >= 4 and f[0].isdigit():
                thermo_rows.append(f)
        if line.startswith("WALL_SECONDS"):
            wall = float(line.split()[1])
        if line.startswith("CPU_SECONDS"):
            extra["cpu"] = float(line.split()[1])
        if line.startswith("BUSY_CORES_BEFORE"):
            extra["before"] = float(line.split()[1])
        if line.startswith("HOST_BUSY_CORES"):
            extra["host"] = float(line.split()[1])
    return runs, wall, extra


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out"
    rows = {}
    print("| case | file | procs | steps measured | loop wall s | particle-steps/s | per core | Pair % | Neigh % | Comm % | Other(fixes) % | coordination start->end | whole job wall s | our cores busy | host cores busy | busy cores before |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for path in sorted(glob.glob(os.path.join(out, "*", "*.out"))):
        runs, wall, extra = parse(path)
        rot = [r for r in runs if r["phase"] == "rotate" and r["steps"] > 0]
        if not rot:
            continue
        r = rot[-1]
        case = os.path.basename(os.path.dirname(path))
        if case not in ("seed", "quick", "liner"):
            continue
        pss = r["atoms"] * r["steps"] / r["loop"]
        zc = "-"
        if r["thermo"]:
            a = r["atoms"]
            zc = "%.2f->%.2f" % (float(r["thermo"][0][3]) / a, float(r["thermo"][-1][3]) / a)
        p = r["parts"]
        ours = "%.2f" % (extra["cpu"] / wall) if wall and "cpu" in extra else "-"
        host = "%.2f" % extra["host"] if "host" in extra else "-"
        before = "%.2f" % extra["before"] if "before" in extra else "-"
        print("| %s | %s | %d | %d | %.3f | %.4g | %.4g | %.1f | %.1f | %.1f | %.1f | %s | %s | %s | %s | %s |" % (
            case, os.path.basename(path), r["np"], r["steps"], r["loop"], pss, pss / r["np"],
            p.get("Pair", 0), p.get("Neigh", 0), p.get("Comm", 0), p.get("Other", 0), zc,
            "%.1f" % wall if wall is not None else "-", ours, host, before))
        rows.setdefault((case, r["np"]), []).append((pss, r["loop"], wall))
    print()
    print("| case | procs | n | median particle-steps/s | min | max | median per core | median whole-job wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for (case, np_), v in sorted(rows.items()):
        ps = [x[0] for x in v]
        walls = [x[2] for x in v if x[2] is not None]
        print("| %s | %d | %d | %.4g | %.4g | %.4g | %.4g | %s |" % (
            case, np_, len(v), statistics.median(ps), min(ps), max(ps), statistics.median(ps) / np_,
            "%.1f" % statistics.median(walls) if walls else "-"))


if __name__ == "__main__":
    main()
