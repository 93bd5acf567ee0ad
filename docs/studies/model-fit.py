#!/usr/bin/env python3
"""Fits the effective-gap model's five constants (docs/model.md 4) on the committed studies
shapes.csv, amplitude.csv and fill.csv (model-fill.csv and the unseen cavities stay out: they
check the fit).

A transcription of crates/analyze/src/model.rs for fitting only: the profiles are evaluated
from the STL files directly (the divergence theorem on clipped facets, as
crates/scene/src/profile.rs), the constants found by Nelder-Mead on the squared differences
(weight 1 above each case's simulated peak, 0.3 at and below it); then the column limit's share
(fit_column_share, from docs/studies/model.csv). The Rust model is the one
gdamp uses; docs/studies/model.py tabulates it and tests/model.rs keeps that table true.

    pip install numpy scipy && python3 docs/studies/model-fit.py      # a few minutes
"""
import csv
import math
import os
import struct

import numpy as np
from scipy.optimize import minimize

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MESHES = os.path.join(ROOT, "fixtures", "meshes")
STUDIES = os.path.join(ROOT, "docs", "studies")
PACKING = 0.60
SMOOTH_MAX_POWER = 4.0


def stl(path):
    b = open(path, "rb").read()
    n = struct.unpack("<I", b[80:84])[0]
    return [np.array(struct.unpack("<12f", b[84 + 50 * i:132 + 50 * i])[3:]).reshape(3, 3)
            for i in range(n)]


def below(tris, s, sign=1.0):
    """Volume and first moment along x of a closed outward mesh's inside with x <= s."""
    v = m = 0.0
    for t in tris:
        poly = []
        for i in range(3):
            a, b = t[i], t[(i + 1) % 3]
            if a[0] <= s:
                poly.append(a)
            if (a[0] <= s) != (b[0] <= s):
                poly.append(a + (s - a[0]) / (b[0] - a[0]) * (b - a))
        for k in range(1, len(poly) - 1):
            q = [poly[0], poly[k], poly[k + 1]]
            nx = np.cross(q[1] - q[0], q[2] - q[0])[0] / 2  # area times outward n_x
            x = [p[0] for p in q]
            mean = sum(x) / 3
            square = (x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[0] * x[1] + x[1] * x[2] + x[0] * x[2]) / 6
            v += nx * (mean - s)
            m += nx * (square - s * s) / 2
    return sign * v, sign * m


class Profile:
    """V(s), M(s) tabulated finely (the fit needs speed, not the last digit)."""

    def __init__(self, lo, hi, f, n=400):
        self.lo, self.hi = lo, hi
        self.s = np.linspace(lo, hi, n)
        vm = np.array([f(x) for x in self.s])
        self.v, self.m = vm[:, 0], vm[:, 1]
        self.total, self.moment = self.v[-1], self.m[-1]

    @staticmethod
    def box(length, section):
        a = -length / 2
        return Profile(a, -a, lambda x: (section * (min(x, -a) - a), section * (min(x, -a) ** 2 - a * a) / 2))

    @staticmethod
    def mesh(name, obstacle=None):
        t = stl(os.path.join(MESHES, name))
        o = stl(os.path.join(MESHES, obstacle)) if obstacle else []
        xs = [p[0] for tri in t for p in tri]

        def f(x):
            v, m = below(t, x)
            ov, om = below(o, x) if o else (0.0, 0.0)
            return v - ov, m - om
        return Profile(min(xs), max(xs), f)

    def at(self, x):
        return np.interp(x, self.s, self.v), np.interp(x, self.s, self.m)

    def end_centroid(self, vol, low):
        a, b = self.lo, self.hi
        for _ in range(60):
            mid = (a + b) / 2
            v = self.at(mid)[0]
            if (v < vol) if low else (self.total - v > vol):
                a = mid
            else:
                b = mid
        v, m = self.at((a + b) / 2)
        return m / v if low else (self.moment - m) / (self.total - v)


def phase(c):
    a, b = 0.0, math.pi
    for _ in range(100):
        mid = (a + b) / 2
        if mid - math.sin(mid) < c:
            a = mid
        else:
            b = mid
    return a


def quasi(gap, amplitude):
    if gap <= 0 or amplitude < gap / math.pi:
        return 0.0
    return (1 - math.cos(phase(gap / amplitude))) ** 2 / 4


def model(point, c):
    cloud, smooth, scale, kappa, power = c
    profile, grains, diameter, mu, amplitude = point["profile"], point["grains"], point["d"], point["mu"], point["A"]
    depth = diameter * (cloud + smooth * math.exp(-mu / scale))
    packed = grains / PACKING
    cloud_volume = depth * profile.total / (profile.hi - profile.lo)
    p = SMOOTH_MAX_POWER
    lump = min((packed ** p + cloud_volume ** p) ** (1 / p), profile.total * (1 - 1e-9))
    gap = profile.end_centroid(lump, False) - profile.end_centroid(lump, True)
    peak = kappa * gap / math.pi
    if amplitude > peak:
        return quasi(gap, amplitude)
    return quasi(gap, peak) * (amplitude / peak) ** power


def points():
    seed_grains = 507 * 4 / 3 * math.pi * 0.002 ** 3
    box = Profile.box(0.05, 0.0025)
    shapes = {"cube": Profile.mesh("cube.stl"), "hourglass-1": Profile.mesh("hourglass-1.stl"),
              "hourglass-2": Profile.mesh("hourglass-2.stl"), "sphere": Profile.mesh("sphere.stl"),
              "hexagon": Profile.mesh("hexagon.stl"),
              "obstacle": Profile.mesh("obstacle-box.stl", "obstacle-post.stl")}
    out = []

    def rows(name):
        path = os.path.join(STUDIES, f"{name}.csv")
        if not os.path.exists(path):
            return []
        return [r for r in csv.DictReader(open(path)) if r["status"] == "ok" and r["eta_mean"]]
    for r in rows("shapes"):
        case = os.path.basename(r["container.mesh"]).removesuffix(".stl").removesuffix("-box")
        out.append(dict(case=case, profile=shapes[case], grains=seed_grains, d=0.004, mu=0.1,
                        A=float(r["drive.amplitude"]), eta=float(r["eta_mean"])))
    for r in rows("amplitude"):
        out.append(dict(case="seed friction " + r["material.friction"], profile=box, grains=seed_grains,
                        d=0.004, mu=float(r["material.friction"]), A=float(r["drive.amplitude"]),
                        eta=float(r["eta_mean"])))
    for study in ("fill",):
        for r in rows(study):
            f = float(r["particles.solid_fraction"])
            out.append(dict(case=f"{study} {f}", profile=box, grains=f * 0.05 ** 3, d=0.004, mu=0.1,
                            A=float(r["drive.amplitude"]), eta=float(r["eta_mean"])))
    peak = {}
    for p in out:
        if p["case"] not in peak or p["eta"] > peak[p["case"]][1]:
            peak[p["case"]] = (p["A"], p["eta"])
    for p in out:
        p["above"] = p["A"] > peak[p["case"]][0]
    return out


def main():
    pts = points()

    def loss(c):
        if c[2] <= 1e-3 or c[3] < 1:
            return 1e9
        return sum((1.0 if p["above"] else 0.3) * (model(p, c) - p["eta"]) ** 2 for p in pts)
    fit = minimize(loss, [3.456, 3.671, 0.1029, 1.283, 2.517], method="Nelder-Mead",
                   options={"maxiter": 3000, "xatol": 1e-5, "fatol": 1e-9})
    c = fit.x
    above = [model(p, c) - p["eta"] for p in pts if p["above"]]
    below_ = [model(p, c) - p["eta"] for p in pts if not p["above"]]
    print(f"{len(pts)} points ({len(above)} above their peak); sum of squares {fit.fun:.5f}")
    print(f"rms above {np.sqrt(np.mean(np.square(above))):.4f}, at and below {np.sqrt(np.mean(np.square(below_))):.4f}")
    for i, name in enumerate(["CLOUD_DIAMETERS", "CLOUD_DIAMETERS_SMOOTH", "CLOUD_FRICTION_SCALE",
                              "PEAK_OVER_A0", "GAS_EXPONENT"]):
        inside = [c[i] * f for f in np.linspace(0.5, 1.5, 41)
                  if loss([*c[:i], c[i] * f, *c[i + 1:]]) <= 1.1 * fit.fun]
        print(f"{name} = {c[i]:.4g}  (loss within 10%: {min(inside):.4g} to {max(inside):.4g})")


def fit_column_share():
    """COLUMN_SHARE_EXPONENT: where a cavity's two limits (the conforming lump, the grains keeping
    their lines; docs/model.md 3) lie further apart than the fit's spread above the peak, the model
    is share x columns + (1 - share) x conforming with share = 0.5 min(1, (A / A_peak)^-k). k is
    fitted on the fitted studies' such cavities (the necked hour-glass, the box with a post), the
    two limits read from docs/studies/model.csv (gdamp's own, which do not depend on k)."""
    rows = [r for r in csv.DictReader(open(os.path.join(STUDIES, "model.csv"))) if r["eta_columns"]]
    cases = {}
    for r in rows:
        cases.setdefault((r["set"], r["case"]), []).append(r)
    apart = lambda rs: max(abs(float(r["eta_conforming"]) - float(r["eta_columns"])) / 2
                           for r in rs if r["side"] == "above")
    shaped = {k: rs for k, rs in cases.items() if apart(rs) > 0.034}

    def model_at(r, k):
        share = 0.5 * min(1.0, (float(r["amplitude_mm"]) / float(r["predicted_peak_mm"])) ** -k)
        return share * float(r["eta_columns"]) + (1 - share) * float(r["eta_conforming"])

    def loss(k):
        return sum((1.0 if r["side"] == "above" else 0.3) * (model_at(r, k) - float(r["eta_simulated"])) ** 2
                   for (which, _), rs in shaped.items() if which == "fitted" for r in rs)
    from scipy.optimize import minimize_scalar
    k = minimize_scalar(loss, bounds=(0.0, 10.0), method="bounded").x
    inside = [k * f for f in np.linspace(0.02, 4, 400) if loss(k * f) <= 1.1 * loss(k)]
    print(f"COLUMN_SHARE_EXPONENT = {k:.3g}  (loss within 10%: {min(inside):.3g} to {max(inside):.3g})")
    for (which, case), rs in shaped.items():
        above = max(abs(model_at(r, k) - float(r["eta_simulated"])) for r in rs if r["side"] == "above")
        print(f"  {which} {case}: max abs diff above the peak {above:.3f}")


if __name__ == "__main__":
    main()
    fit_column_share()
