"""Checks `gdamp export --vtk DIR` with an independent reader (meshio): every file the .pvd names
opens, grains are vertices with radius, velocity, angular_velocity and cavity per point, the
container is triangles, times increase, and the grains stay within the container's extent.

    python3 tests/conformance/check_vtk.py DIR GRAINS TRIANGLES
"""
import sys
import xml.etree.ElementTree as ET

import meshio

d, grains, triangles = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
sets = ET.parse(f"{d}/run.pvd").getroot().find("Collection").findall("DataSet")
problems = []
times = sorted({float(s.get("timestep")) for s in sets})
by_time = {}
for s in sets:
    by_time.setdefault(float(s.get("timestep")), {})[s.get("part")] = s.get("file")
if len(by_time) < 2 or any(set(p) != {"0", "1"} for p in by_time.values()):
    problems.append(f"{len(by_time)} times, parts {[sorted(p) for p in by_time.values()][:3]}")
for t in times:
    g = meshio.read(f"{d}/{by_time[t]['0']}")
    c = meshio.read(f"{d}/{by_time[t]['1']}")
    if g.points.shape != (grains, 3) or [b.type for b in g.cells] != ["vertex"]:
        problems.append(f"t={t}: grains {g.points.shape}, cells {[b.type for b in g.cells]}")
    for key, width in [("radius", 1), ("velocity", 3), ("angular_velocity", 3), ("cavity", 1)]:
        a = g.point_data.get(key)
        if a is None or a.shape[0] != grains or (a.shape[1] if a.ndim > 1 else 1) != width:
            problems.append(f"t={t}: point data {key}: {None if a is None else a.shape}")
    if [b.type for b in c.cells] != ["triangle"] or len(c.cells[0].data) != triangles:
        problems.append(f"t={t}: container cells {[(b.type, len(b.data)) for b in c.cells]}, want {triangles} triangles")
    lo, hi = c.points.min(axis=0), c.points.max(axis=0)
    if (g.points < lo - 1e-6).any() or (g.points > hi + 1e-6).any():
        problems.append(f"t={t}: grains outside the container's extent {lo} .. {hi}")
    if problems:
        break
if problems:
    print("check_vtk: FAILED: " + "; ".join(problems))
    sys.exit(1)
print(f"check_vtk: {len(times)} frames of {grains} grains and {triangles} wall triangles read by meshio")
