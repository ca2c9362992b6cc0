#!/usr/bin/env python3
"""Writes a closed OBJ mesh of a round part revolved about its z axis (units: millimetres).

The profile is a list of (radius, z) points from the bottom centre to the top centre.
The default is the chamfered dowel pin in assets/: 10 mm across, 30 mm long, 1 mm x 45 deg
chamfers at both ends, its axis the file's z axis and its bottom face at z = 0.

    scripts/make_part_mesh.py assets/pin_10x30_chamfered.obj
    scripts/make_part_mesh.py out.obj --diameter 8 --length 40 --chamfer 0.5
"""
import argparse
import math


def revolve(profile, segments):
    """Vertices and counter-clockwise triangles of the surface of revolution of `profile`."""
    vertices, faces = [], []
    rings = []
    for r, z in profile:
        if r == 0:
            rings.append([len(vertices)])
            vertices.append((0.0, 0.0, z))
        else:
            ring = []
            for i in range(segments):
                a = 2 * math.pi * i / segments
                ring.append(len(vertices))
                vertices.append((r * math.cos(a), r * math.sin(a), z))
            rings.append(ring)
    for lower, upper in zip(rings, rings[1:]):
        for i in range(segments):
            j = (i + 1) % segments
            if len(lower) == 1:  # bottom cap fan, facing down
                faces.append((lower[0], upper[j], upper[i]))
            elif len(upper) == 1:  # top cap fan, facing up
                faces.append((lower[i], lower[j], upper[0]))
            else:
                faces.append((lower[i], lower[j], upper[j]))
                faces.append((lower[i], upper[j], upper[i]))
    return vertices, faces


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="OBJ file to write")
    parser.add_argument("--diameter", type=float, default=10.0, help="mm (default 10)")
    parser.add_argument("--length", type=float, default=30.0, help="mm (default 30)")
    parser.add_argument("--chamfer", type=float, default=1.0, help="45-degree chamfer, mm (default 1)")
    parser.add_argument("--segments", type=int, default=48, help="facets around (default 48)")
    args = parser.parse_args()
    r, L, c = args.diameter / 2, args.length, args.chamfer
    if not (0 <= c < r and 2 * c < L):
        parser.error("the chamfer must be smaller than the radius and half the length")
    profile = [(0, 0), (r - c, 0), (r, c), (r, L - c), (r - c, L), (0, L)]
    profile = [p for k, p in enumerate(profile) if k == 0 or p != profile[k - 1]]
    vertices, faces = revolve(profile, args.segments)
    with open(args.out, "w") as f:
        f.write(f"# round part, {args.diameter:g} mm x {args.length:g} mm, chamfer {c:g} mm; "
                "units mm, axis z, bottom face at z = 0\n")
        for v in vertices:
            f.write("v %.6f %.6f %.6f\n" % v)
        for a, b, c3 in faces:
            f.write(f"f {a + 1} {b + 1} {c3 + 1}\n")
    print(f"wrote {args.out}: {len(vertices)} vertices, {len(faces)} triangles")


if __name__ == "__main__":
    main()
