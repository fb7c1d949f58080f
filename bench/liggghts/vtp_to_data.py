#!/usr/bin/python3
"""Turn a millsim particle file (VTK PolyData, raw appended Float64/Int64 arrays with UInt64
headers, as src/io/vtk_writer.cpp writes it) into a LIGGGHTS data file for atom_style
granular, so that LIGGGHTS can start from the same charge (bench/seed_side_by_side.sh).

Atoms lines are "id type diameter density x y z", Velocities lines "id vx vy vz wx wy wz";
every ball is type 1 (type 2 is the walls' material in in.mill_common). The box is the
decks' domain: |x|, |y| <= D/2 + 0.01, |z| <= L/2 + 0.005. The tangential contact history is
not carried (LIGGGHTS starts its springs at zero), which matters for a timing run only in
its first steps.

Usage: vtp_to_data.py PARTICLES.vtp OUT.data --diameter D --length L --density RHO
Standard library only.
"""
import argparse
import re
import struct


def read_vtp(path):
    raw = open(path, "rb").read()
    start = raw.index(b"<AppendedData")
    blob = raw[raw.index(b"_", start) + 1:]
    header = raw[:start].decode()
    arrays = {}
    for m in re.finditer(r"<DataArray ([^>]*)/>", header):
        attrs = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1)))
        offset = int(attrs["offset"])
        (nbytes,) = struct.unpack_from("<Q", blob, offset)
        code = {"Float64": "d", "Int64": "q"}[attrs["type"]]
        values = struct.unpack_from("<%d%s" % (nbytes // 8, code), blob, offset + 8)
        k = int(attrs.get("NumberOfComponents", "1"))
        arrays[attrs["Name"]] = [values[i:i + k] for i in range(0, len(values), k)]
    return arrays


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("vtp")
    ap.add_argument("out")
    ap.add_argument("--diameter", type=float, required=True, help="mill diameter (m)")
    ap.add_argument("--length", type=float, required=True, help="mill length (m)")
    ap.add_argument("--density", type=float, required=True, help="ball density (kg/m3)")
    a = ap.parse_args()
    p = read_vtp(a.vtp)
    x, v, w, r = p["Points"], p["velocity"], p["angular_velocity"], p["radius"]
    bx, bz = 0.5 * a.diameter + 0.01, 0.5 * a.length + 0.005
    with open(a.out, "w") as f:
        f.write("millsim charge from %s\n\n%d atoms\n2 atom types\n\n" % (a.vtp, len(x)))
        f.write("%.6f %.6f xlo xhi\n%.6f %.6f ylo yhi\n%.6f %.6f zlo zhi\n\n"
                % (-bx, bx, -bx, bx, -bz, bz))
        f.write("Atoms\n\n")
        for i, (c, rad) in enumerate(zip(x, r)):
            f.write("%d 1 %.17g %.17g %.17g %.17g %.17g\n"
                    % (i + 1, 2.0 * rad[0], a.density, c[0], c[1], c[2]))
        f.write("\nVelocities\n\n")
        for i, (u, s) in enumerate(zip(v, w)):
            f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % ((i + 1,) + u + s))
    print("wrote %s: %d balls" % (a.out, len(x)))


if __name__ == "__main__":
    main()
