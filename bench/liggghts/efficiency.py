#!/usr/bin/env python3
"""Efficiency per period from the dissipation file written by seed.in (-var diss 1).

The file (fix ave/time, window of navg steps, every step sampled) has the columns
    step  <t>  dt  <k>  <x_wall>  <v_wall>  <F_x>  <P>
each the mean over the navg steps of the window that ends at `step`:
  t      simulation time, k = floor((t - dt/2)/T) the period the step closes,
  F_x    x force of the walls on all particles (sum of f_force_walls[1], store_force yes),
  P      = v_wall * F_x, the power the walls put into the granulate.
Energy of a window = <P> * navg * dt (the exact sum of P dt over its steps). In steady state
the energy put in per period is the energy dissipated, E_diss = integral_T v_wall F_x dt
(PHYSICS.md section 5), and eta = E_diss / (4 M A^2 w^2).

A window must lie inside one period (<k> an integer): navg must divide T/dt and the measured
run must start at a period boundary (ntr*dttr a multiple of T).

Files without the k column (7 columns, older seed.in) need --t0 and --s0: the time at step s0.

usage: efficiency.py dissipation.txt [--A 0.0128] [--f 5] [--M 0.13252] [--skip N]
prints one line per complete period, then the mean and sample s.d. of eta over periods >= N.
"""
import argparse, math, sys

ap = argparse.ArgumentParser()
ap.add_argument("file")
ap.add_argument("--A", type=float, default=0.0128, help="amplitude [m]")
ap.add_argument("--f", type=float, default=5.0, help="frequency [Hz]")
ap.add_argument("--M", type=float, default=0.13252, help="particle mass [kg]")
ap.add_argument("--skip", type=int, default=0,
                help="leave periods with index < SKIP (period k is [kT, (k+1)T]) out of the mean")
ap.add_argument("--t0", type=float, help="(7-column files) time at step s0")
ap.add_argument("--s0", type=int, help="(7-column files) step at time t0")
a = ap.parse_args()

T = 1.0 / a.f
w = 2 * math.pi * a.f
Emax = 4 * a.M * a.A ** 2 * w ** 2

rows = []  # (step, dt, k, P)
for line in open(a.file):
    if line.startswith("#") or not line.strip():
        continue
    c = line.split()
    step, dt = int(c[0]), float(c[2])
    if len(c) >= 8:
        k, p = float(c[3]), float(c[7])
    else:
        if a.t0 is None or a.s0 is None:
            sys.exit("file without the period column: give --t0 and --s0")
        k, p = None, float(c[6])
    rows.append([step, dt, k, p])
if len(rows) < 2:
    sys.exit("need at least two windows")
navg = rows[1][0] - rows[0][0]
dt = rows[0][1]
if any(r[1] != dt for r in rows) or any(rows[i + 1][0] - rows[i][0] != navg for i in range(len(rows) - 1)):
    sys.exit("dt or window length changes within the file")
for r in rows:
    if r[2] is None:  # period of the first and of the last step of the window
        t_last = a.t0 + (r[0] - a.s0) * dt
        t_first = t_last - (navg - 1) * dt
        k0, k1 = math.floor((t_first - 0.5 * dt) / T), math.floor((t_last - 0.5 * dt) / T)
        r[2] = k0 if k0 == k1 else k0 + 0.5
periods = {}
for step, _, k, p in rows:
    if k != math.floor(k):
        sys.exit("window ending at step %d straddles a period boundary (<k> = %g): navg must "
                 "divide T/dt and the measured run must start at a period boundary" % (step, k))
    e, n = periods.get(int(k), (0.0, 0))
    periods[int(k)] = (e + p * navg * dt, n + 1)

full = int(round(T / (navg * dt)))
print("# dt=%g navg=%d windows/period=%d Emax=%.6g J (M=%g A=%g f=%g)" % (dt, navg, full, Emax, a.M, a.A, a.f))
print("# period t_start[s] E_diss[J] eta")
etas = []
for k in sorted(periods):
    e, n = periods[k]
    if n != full:
        print("# period %d incomplete (%d of %d windows), left out" % (k, n, full))
        continue
    eta = e / Emax
    print("%d %.4f %.6g %.5f" % (k, k * T, e, eta))
    if k >= a.skip:
        etas.append(eta)
if etas:
    m = sum(etas) / len(etas)
    sd = (sum((x - m) ** 2 for x in etas) / (len(etas) - 1)) ** 0.5 if len(etas) > 1 else 0.0
    print("eta_mean=%.5f eta_sd=%.5f periods=%d skip=%d" % (m, sd, len(etas), a.skip))
