#!/usr/bin/env python3
"""Write box.stl: a closed cube [0,L]^3 (L = 50 mm by default, units: mm, scale 0.001 in
LIGGGHTS) made of 12 triangles, normals pointing inward (into the box, where the particles are).

LIGGGHTS computes mesh contacts from either side of a triangle, so the normal direction does
not change the contact force; inward normals are written for clarity and consistency."""
import sys

L = float(sys.argv[1]) if len(sys.argv) > 1 else 50.0
out = sys.argv[2] if len(sys.argv) > 2 else "box.stl"

def sub(a, b): return [a[i] - b[i] for i in range(3)]
def cross(a, b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
def dot(a, b): return sum(a[i]*b[i] for i in range(3))

c = [L/2]*3
tris = []
# each face: axis, side (0 or L); two triangles
for ax in range(3):
    u, v = [(1, 2), (2, 0), (0, 1)][ax]
    for side in (0.0, L):
        quad = []
        for (a, b) in ((0, 0), (L, 0), (L, L), (0, L)):
            p = [0.0]*3
            p[ax] = side; p[u] = a; p[v] = b
            quad.append(p)
        for t in ((quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])):
            n = cross(sub(t[1], t[0]), sub(t[2], t[0]))
            centroid = [sum(p[i] for p in t)/3 for i in range(3)]
            if dot(n, sub(c, centroid)) < 0:     # make the normal point inward
                t = (t[0], t[2], t[1]); n = [-x for x in n]
            m = dot(n, n) ** 0.5
            tris.append(([x/m for x in n], t))
assert len(tris) == 12
with open(out, "w") as f:
    f.write("solid box\n")
    for n, t in tris:
        f.write("  facet normal %g %g %g\n    outer loop\n" % tuple(n))
        for p in t:
            f.write("      vertex %g %g %g\n" % tuple(p))
        f.write("    endloop\n  endfacet\n")
    f.write("endsolid box\n")
