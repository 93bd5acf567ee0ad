#!/usr/bin/env python3
"""Oblique single impacts in LIGGGHTS 3.8.0 (oblique.in): all cases x time steps x entry phases.

    bench/liggghts/oblique.py [--liggghts BIN] [--out CSV] [--edges CSV] [--keep]

Targets: wall (one sphere on the fixed mesh face x = 0) and pair (two spheres head-on along x,
no mesh). Cases: V = 0.8 m/s normal, VT = 0.05 (stick) and 1.0 m/s (slide). Time steps
tau_H/10, /100, /1000 with tau_H = 1.2708e-5 s. Entry phases k = 0..7: initial surface gap
(3 + k/8) V dt. Each run lasts ceil(4e-5/dt) + 10 steps (the contact lasts ~1.5e-5 s).

Writes results/oblique.csv (next to this script unless --out) with the columns
    target,case,vn,vt,dt,dt_over_tau,phase,restitution,vt_ratio,spin_ratio,tangential_restitution
and results/oblique_edges.csv (unless --edges ''), the same columns with `edge` for `phase`:
the two one-sided limits of the entry phase at its discontinuity (see gap_for / EDGES):
first_overlap_vdt (the first contact step has overlap ~V dt, gap -> 3 V dt from above) and
first_overlap_0 (the first contact step has overlap ~0, gap -> 4 V dt from below).
Prints per (target, case, dt) the min..max over the phases, the edges, then the check of the
sliding case against the exact answer (friction mu F_n during the whole contact):
    vt_ratio = 1 - mu (1 + e) V / VT,  spin_ratio = c mu (1 + e) V / VT,  c = 2.5 wall, 1.25 pair
with e the restitution of the same run.

Definitions (R = 2 mm; n = normal into the (first) particle, t = +y, spin about n x t):
  wall: n = +x, n x t = +z; after the contact
        restitution = vx/V, vt_ratio = vy/VT, spin_ratio = R wz/VT,
        tangential_restitution = -(vy - R wz)/VT        (contact point at -R x)
  pair: n = -x (from sphere 2 into sphere 1), n x t = -z; sphere 1 at lower x;
        restitution = (vx2 - vx1)/V, vt_ratio = (vy1 - vy2)/VT, spin_ratio = -R wz1/VT,
        tangential_restitution = -((vy1 - vy2) + R (wz1 + wz2))/VT
        (contact point of 1 at +R x: velocity vy1 + R wz1; of 2 at -R x: vy2 - R wz2)
Python 3 standard library only. LIGGGHTS runs in a temporary directory (it writes log files).
"""
import argparse, csv, math, os, shutil, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
R = 0.002
MU = 0.1
TAU_H = 1.2708e-5
V = 0.8
CASES = [("stick", 0.05), ("slide", 1.0)]
DT_OVER_TAU = [0.1, 0.01, 0.001]
DTS = [1.2708e-6, 1.2708e-7, 1.2708e-8]   # tau_H/10, /100, /1000 as given
PHASES = range(8)
COLS = ["target", "case", "vn", "vt", "dt", "dt_over_tau", "phase",
        "restitution", "vt_ratio", "spin_ratio", "tangential_restitution"]


def run_one(binary, work, target, vt, dt, gap):
    steps = math.ceil(4.0e-5 / dt) + 10
    args = [binary, "-in", "oblique.in", "-echo", "none", "-log", "log.liggghts",
            "-var", "target", target, "-var", "V", repr(V), "-var", "VT", repr(vt),
            "-var", "dt", repr(dt), "-var", "gap", repr(gap), "-var", "steps", str(steps)]
    p = subprocess.run(args, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True)
    line = [l for l in p.stdout.splitlines() if l.startswith("RESULT")]
    if p.returncode != 0 or not line:
        sys.exit("liggghts failed (%s):\n%s" % (" ".join(args), p.stdout[-3000:]))
    d = dict(kv.split("=", 1) for kv in line[-1].split()[1:])
    f = {k: float(d[k]) for k in ("vx1", "vy1", "wz1", "vx2", "vy2", "wz2", "sep")}
    if f["sep"] <= 0.0:
        sys.exit("contact not over at the end: %s" % line[-1])
    if target == "wall":
        e = f["vx1"] / V
        vt_ratio = f["vy1"] / vt
        spin = R * f["wz1"] / vt
        et = -(f["vy1"] - R * f["wz1"]) / vt
    else:
        e = (f["vx2"] - f["vx1"]) / V
        vt_ratio = (f["vy1"] - f["vy2"]) / vt
        spin = -R * f["wz1"] / vt
        et = -((f["vy1"] - f["vy2"]) + R * (f["wz1"] + f["wz2"])) / vt
        # symmetry of the pair: the two spheres must end mirrored
        if abs(f["wz1"] - f["wz2"]) > 1e-9 * max(1.0, abs(f["wz1"])):
            print("warning: pair spins differ: %r %r" % (f["wz1"], f["wz2"]), file=sys.stderr)
    if e <= 0.0:
        sys.exit("no rebound: %s" % line[-1])
    return dict(restitution=e, vt_ratio=vt_ratio, spin_ratio=spin, tangential_restitution=et)


def gap_for(target, vt, dt, n, s):
    """Initial surface gap for which the overlap at step n is s (s < 0: still apart).
    Before the contact the spheres move by V dt per step along x (no force); for the pair the
    relative tangential motion also separates the centres in y, by n VT dt at step n."""
    if target == "wall":
        return n * V * dt - s
    return n * V * dt - 2.0 * R + math.sqrt((2.0 * R - s) ** 2 - (n * vt * dt) ** 2)


# the two one-sided limits of the entry phase at its discontinuity (the first contact step
# having zero overlap): (step, overlap/(V dt)) = (3, -1e-6): no contact at step 3, the first
# overlap at step 4 is ~V dt (gap -> 3 V dt from above); (4, +1e-6): the first overlap is ~0
# (gap -> 4 V dt from below)
EDGES = [("first_overlap_vdt", 3, -1e-6), ("first_overlap_0", 4, 1e-6)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--liggghts", default=os.environ.get("LIGGGHTS", "liggghts"))
    ap.add_argument("--out", default=os.path.join(HERE, "results", "oblique.csv"))
    ap.add_argument("--edges", default=os.path.join(HERE, "results", "oblique_edges.csv"),
                    help="CSV of the two one-sided limits of the entry phase ('' to skip)")
    ap.add_argument("--keep", action="store_true", help="keep the work directory")
    a = ap.parse_args()

    work = tempfile.mkdtemp(prefix="liggghts-oblique.")
    shutil.copy(os.path.join(HERE, "oblique.in"), work)
    if os.path.exists(os.path.join(HERE, "box.stl")):
        shutil.copy(os.path.join(HERE, "box.stl"), work)
    else:
        subprocess.check_call([sys.executable, os.path.join(HERE, "gen_box.py"), "50",
                               os.path.join(work, "box.stl")])
    rows, edges = [], []
    for target in ("wall", "pair"):
        for case, vt in CASES:
            for dt, dto in zip(DTS, DT_OVER_TAU):
                for k in PHASES:
                    gap = (3.0 + k / 8.0) * V * dt
                    r = run_one(a.liggghts, work, target, vt, dt, gap)
                    r.update(target=target, case=case, vn=V, vt=vt, dt=dt, dt_over_tau=dto,
                             phase=k)
                    rows.append(r)
                if a.edges:
                    # the entry phase is discontinuous where the first contact step has zero
                    # overlap: sample both sides (first overlap -> V dt and -> 0)
                    for name, n, s in EDGES:
                        r = run_one(a.liggghts, work, target, vt, dt,
                                    gap_for(target, vt, dt, n, s * V * dt))
                        r.update(target=target, case=case, vn=V, vt=vt, dt=dt,
                                 dt_over_tau=dto, edge=name)
                        edges.append(r)

    def write(path, cols, rr):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(cols)
            for r in rr:
                w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in cols])
    write(a.out, COLS, rows)
    if a.edges:
        write(a.edges, [c if c != "phase" else "edge" for c in COLS], edges)
    if a.keep:
        print("work dir:", work, file=sys.stderr)
    else:
        shutil.rmtree(work)

    def pick(rr, target, case, dto):
        return [r for r in rr if r["target"] == target and r["case"] == case
                and r["dt_over_tau"] == dto]

    def rng(sel, c, fmt="%.4f"):
        v = [r[c] for r in sel]
        return (fmt % min(v)) + ".." + (fmt % max(v))

    print("min..max over the 8 entry phases (V = 0.8 m/s, tau_H = %g s)" % TAU_H)
    print("| target | case | VT | dt/tau_H | vt_ratio | spin_ratio | restitution | tangential_restitution |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for target in ("wall", "pair"):
        for case, vt in CASES:
            for dto in DT_OVER_TAU:
                sel = pick(rows, target, case, dto)
                print("| %s | %s | %g | %g | %s | %s | %s | %s |" % (
                    target, case, vt, dto, rng(sel, "vt_ratio"), rng(sel, "spin_ratio"),
                    rng(sel, "restitution", "%.5f"), rng(sel, "tangential_restitution")))

    if a.edges:
        print("\nedges of the entry phase: first contact overlap ~V dt (gap -> 3 V dt from above)"
              " and ~0 (gap -> 4 V dt from below); 'all' = 8 phases + edges")
        print("| target | case | dt/tau_H | vt_ratio first ov. ~V dt / ~0 | spin_ratio ~V dt / ~0 | vt_ratio all | spin_ratio all |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        for target in ("wall", "pair"):
            for case, vt in CASES:
                for dto in DT_OVER_TAU:
                    ee = pick(edges, target, case, dto)
                    al = pick(rows, target, case, dto) + ee
                    print("| %s | %s | %g | %s | %s | %s | %s |" % (
                        target, case, dto,
                        " / ".join("%.4f" % r["vt_ratio"] for r in ee),
                        " / ".join("%.4f" % r["spin_ratio"] for r in ee),
                        rng(al, "vt_ratio"), rng(al, "spin_ratio")))

    print("\nsliding case against the exact answer (e of the same run, 8 phases):"
          " vt_ratio = 1 - mu(1+e)V/VT, spin_ratio = c mu(1+e)V/VT")
    print("| target | dt/tau_H | exact vt_ratio | vt_ratio - exact | exact spin_ratio | spin_ratio/exact - 1 |")
    print("| --- | --- | --- | --- | --- | --- |")
    for target, c in (("wall", 2.5), ("pair", 1.25)):
        for dto in DT_OVER_TAU:
            sel = pick(rows, target, "slide", dto)
            vt = sel[0]["vt"]
            ex_v = [1.0 - MU * (1.0 + r["restitution"]) * V / vt for r in sel]
            ex_s = [c * MU * (1.0 + r["restitution"]) * V / vt for r in sel]
            dv = [r["vt_ratio"] - x for r, x in zip(sel, ex_v)]
            ds = [r["spin_ratio"] / x - 1.0 for r, x in zip(sel, ex_s)]
            print("| %s | %g | %.6f..%.6f | %+.2e..%+.2e | %.6f..%.6f | %+.2e..%+.2e |" % (
                target, dto, min(ex_v), max(ex_v), min(dv), max(dv),
                min(ex_s), max(ex_s), min(ds), max(ds)))
    print("\nwrote", a.out, *( [a.edges] if a.edges else []))


if __name__ == "__main__":
    main()
