#!/usr/bin/env python3
"""eta against drive amplitude on the seed scene (the README's amplitude study, thesis 3.1.2),
from Python: one sweep, one frame, one chart.

    python examples/python/eta_vs_amplitude.py                 # 15 amplitudes 4-50 mm, 6 periods
    python examples/python/eta_vs_amplitude.py --points 2 --periods 2 --scene fixtures/scenes/small-fast.toml

Writes OUT/results.csv and OUT/eta.svg (the sweep's own chart, as `gdamp sweep` draws it) and,
when matplotlib is installed, OUT/eta_vs_amplitude.png with the quasi-particle model beside it.
"""

import argparse

import polars as pl

import gdamp

args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
args.add_argument("--scene", help="scene file (default: the seed scene)")
args.add_argument("--points", type=int, default=15, help="amplitudes from 4 to 50 mm")
args.add_argument("--periods", type=int, default=6, help="drive periods per run")
args.add_argument("--out", default="sweep-amplitude-py", help="the sweep's directory")
a = args.parse_args()

# the sweep itself: a few lines
scene = gdamp.Scene.from_file(a.scene) if a.scene else gdamp.Scene()
table = gdamp.sweep(scene, {"drive.amplitude": f"0.004..0.05:{a.points}"}, a.out, periods=a.periods)
table = table.with_columns((pl.col("drive.amplitude") * 1e3).alias("amplitude_mm"))
print(table.select("amplitude_mm", "eta_mean", "eta_stderr", "regime", "eta_quasi_particle"))

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print(f"matplotlib is not installed: the sweep's own chart is {a.out}/eta.svg")
else:
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(table["amplitude_mm"], table["eta_mean"], yerr=table["eta_stderr"], fmt="o-", label="simulated")
    ax.plot(table["amplitude_mm"], table["eta_quasi_particle"], "--", label="quasi-particle model")
    ax.set(xlabel="drive amplitude A [mm]", ylabel="efficiency eta", title=f"{scene.name}: eta against amplitude")
    ax.legend()
    fig.savefig(f"{a.out}/eta_vs_amplitude.png", dpi=120, bbox_inches="tight")
    print(f"wrote {a.out}/eta_vs_amplitude.png")
