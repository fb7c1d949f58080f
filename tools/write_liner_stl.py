#!/usr/bin/python3
"""Write example mill liners as ASCII STL, so that cases ship no binary meshes.

    write_liner_stl.py lifters OUT.stl [--count 20 --height 0.02 --width 0.03 --face-angle-deg 10]
    write_liner_stl.py wave OUT.stl [--waves 20 --amplitude 0.01 --around 400]
    write_liner_stl.py shell OUT.stl [--around 720]

Common options: --radius, --length (the mill, m), --along (facets along the axis),
--units m|mm (the unit the file is written in; the case's [[mill.liner]] `units` must match).

Geometry and conventions (docs/geometry.md): mill axis z, centred at the origin; angles from
the downward vertical, positive towards +x (a shell point at angle phi is (R sin phi, -R cos phi)).
Facet normals follow the vertex order (right-hand rule) and point out of the steel into the
charge side.

lifters: `count` straight bars along the whole length, bar k centred at angle 2 pi k / count,
with the cross-section of millsim's parametric lifters (`mill.lifters.*`, src/geometry/mill.cpp):
a symmetric trapezoid of base `width` on the shell, radial `height`, faces inclined by
`face-angle-deg` from the radial direction. Each bar is a closed prism (sides and two end caps).

wave: the shell's inside as the surface r(phi) = R - A (1 - cos(waves phi)) / 2 (troughs of
depth 0 at the shell, crests A inward), an open tube whose normals point towards the axis.

shell: the wave liner without waves, the shell itself as an inscribed regular polygon of
`around` sides (its vertex lines on the shell, the chord sagitta R (1 - cos(pi/around)) inward
at the facets' middles), for `replaces = "shell"` (docs/geometry.md, section 4).

Only numpy is used.
"""
import argparse
import math
import sys

import numpy as np


def lifter_polygon(radius, height, width, face_angle_deg, phi):
    """The trapezoid of the bar centred at angle phi, counter-clockwise in the x-y plane."""
    outward = np.array([math.sin(phi), -math.cos(phi)])
    along = np.array([math.cos(phi), math.sin(phi)])  # the direction of rotation
    half_base = 0.5 * width
    half_top = half_base - height * math.tan(math.radians(face_angle_deg))
    if half_top <= 0.0:
        raise ValueError("the faces meet below the top: reduce height or face angle")

    def at(t, inward):
        return (radius - inward) * outward + t * along

    polygon = np.array([at(-half_base, 0.0), at(half_base, 0.0),
                        at(half_top, height), at(-half_top, height)])
    x, y = polygon[:, 0], polygon[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return polygon if area > 0.0 else polygon[::-1]


def prism(polygon, length, along):
    """Vertices and facets of a closed prism over a convex CCW polygon, z in [-L/2, L/2]."""
    n = len(polygon)
    z = np.linspace(-0.5 * length, 0.5 * length, along + 1)
    # vertex (i, j): polygon corner i at axial station j
    vertices = np.array([[polygon[i][0], polygon[i][1], z[j]]
                         for i in range(n) for j in range(along + 1)])

    def v(i, j):
        return (i % n) * (along + 1) + j

    facets = []
    for i in range(n):
        for j in range(along):
            # edge vector e = p[i+1] - p[i]; (b0 - a0) x (b1 - a0) = L e x z: outward
            facets.append((v(i, j), v(i + 1, j), v(i + 1, j + 1)))
            facets.append((v(i, j), v(i + 1, j + 1), v(i, j + 1)))
    for i in range(1, n - 1):
        facets.append((v(0, 0), v(i + 1, 0), v(i, 0)))  # low cap, normal -z
        facets.append((v(0, along), v(i, along), v(i + 1, along)))  # high cap, normal +z
    return vertices, np.array(facets)


def lifters(args):
    parts_v, parts_f, offset = [], [], 0
    for k in range(args.count):
        phi = 2.0 * math.pi * k / args.count
        polygon = lifter_polygon(args.radius, args.height, args.width, args.face_angle_deg, phi)
        vertices, facets = prism(polygon, args.length, args.along)
        parts_v.append(vertices)
        parts_f.append(facets + offset)
        offset += len(vertices)
    return np.vstack(parts_v), np.vstack(parts_f)


def wave(args):
    if args.kind == "shell":
        args.waves, args.amplitude = 1, 0.0
    if args.around % args.waves:
        raise ValueError("--around must be a multiple of --waves")
    phi = 2.0 * math.pi * np.arange(args.around) / args.around
    r = args.radius - 0.5 * args.amplitude * (1.0 - np.cos(args.waves * phi))
    z = np.linspace(-0.5 * args.length, 0.5 * args.length, args.along + 1)
    vertices = np.array([[r[i] * math.sin(phi[i]), -r[i] * math.cos(phi[i]), z[j]]
                         for i in range(args.around) for j in range(args.along + 1)])

    def v(i, j):
        return (i % args.around) * (args.along + 1) + j

    facets = []
    for i in range(args.around):
        for j in range(args.along):
            # Counter-clockwise seen from the axis: (z x tangent) points inwards.
            facets.append((v(i, j), v(i, j + 1), v(i + 1, j + 1)))
            facets.append((v(i, j), v(i + 1, j + 1), v(i + 1, j)))
    return vertices, np.array(facets)


def write_ascii_stl(path, name, vertices, facets, scale):
    """Each vertex is formatted once, so facets that share it carry identical text."""
    text = ["%.10g %.10g %.10g" % tuple(scale * p) for p in vertices]
    a, b, c = (vertices[facets[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    lines = ["solid " + name]
    for f, n in zip(facets, normals):
        lines.append("  facet normal %.6g %.6g %.6g" % tuple(n))
        lines.append("    outer loop")
        lines.extend("      vertex " + text[k] for k in f)
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid " + name)
    with open(path, "w") as out:
        out.write("\n".join(lines) + "\n")


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("kind", choices=["lifters", "wave", "shell"])
    parser.add_argument("out")
    parser.add_argument("--radius", type=float, default=0.15, help="mill radius, m")
    parser.add_argument("--length", type=float, default=0.335, help="mill length, m")
    parser.add_argument("--along", type=int, default=1, help="facets along the axis")
    parser.add_argument("--units", choices=["m", "mm"], default="mm")
    parser.add_argument("--count", type=int, default=20, help="lifters: number of bars")
    parser.add_argument("--height", type=float, default=0.02, help="lifters: height, m")
    parser.add_argument("--width", type=float, default=0.03, help="lifters: base width, m")
    parser.add_argument("--face-angle-deg", type=float, default=10.0,
                        help="lifters: face angle from the radial direction")
    parser.add_argument("--waves", type=int, default=20, help="wave: number of waves")
    parser.add_argument("--amplitude", type=float, default=0.01, help="wave: crest height, m")
    parser.add_argument("--around", type=int, default=400, help="wave, shell: facets around")
    args = parser.parse_args(argv)
    try:
        vertices, facets = lifters(args) if args.kind == "lifters" else wave(args)
    except ValueError as e:
        print("write_liner_stl.py: " + str(e), file=sys.stderr)
        return 2
    scale = 1000.0 if args.units == "mm" else 1.0
    write_ascii_stl(args.out, args.kind, vertices, facets, scale)
    print("%s: %d facets (%s)" % (args.out, len(facets), args.units))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
