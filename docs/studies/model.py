#!/usr/bin/env python3
"""The effective-gap model (docs/model.md) against the committed studies.

For every row of the studies below, asks `gdamp predict --json` for the model's eta at that
row's scene (the study's base scene, its `set`, the row's varied values), and writes
docs/studies/model.csv (simulated, predicted and the difference per point), one chart per
cavity in docs/model/, and a summary per cavity against the targets of issue 25.

    cargo build && python3 docs/studies/model.py            # 15 s: a predict per point

The model lives in Rust (crates/analyze/src/model.rs); this script only tabulates and draws.
"""
import csv
import json
import os
import subprocess
import sys
import tomllib

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
STUDIES = os.path.join(ROOT, "fixtures", "studies")
GDAMP = os.environ.get("GDAMP_BIN", os.path.join(ROOT, "target", "debug", "gdamp"))

# (study, which set it belongs to, the varied key that names a cavity within it)
SETS = [
    ("shapes", "fitted", "container.mesh"),
    ("amplitude", "fitted", "material.friction"),
    ("fill", "fitted", "particles.solid_fraction"),
    ("model-fill", "checked", "particles.solid_fraction"),
    ("model-unseen", "unseen", "container.mesh"),
    ("model-two-cavities", "unseen", None),
]
# studies that only refine another's grid near the peak (1.25 mm where that grid is 5 mm): each
# row joins the case of the same name above, its set and its study, so that the simulated peak
# is read to the finer grid. (study, the varied key that names a cavity, or None and the case
# the whole study refines)
PEAKS = [
    ("model-peaks", "container.mesh", None),
    ("model-peaks-box", "material.friction", None),
    ("model-peaks-fill", "particles.solid_fraction", None),
    ("model-peaks-two-cavities", None, "model-two-cavities"),
]
AMPLITUDE = "drive.amplitude"


def case_name(study, key, row):
    if key is None:
        return study
    value = row[key]
    if key == "container.mesh":
        return os.path.basename(value).removesuffix(".stl").removesuffix("-box")
    label = {"material.friction": "seed box friction", "particles.solid_fraction": "box fill"}[key]
    return f"{label} {value}"


def predict(study_file, overrides):
    args = [GDAMP, "predict", "--json"]
    for o in overrides:
        args += ["--set", o]
    out = subprocess.run(args, cwd=STUDIES, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"gdamp predict {overrides} failed: {out.stderr}")
    return json.loads(out.stdout)["effective_gap"]


def rows_of(study):
    with open(os.path.join(ROOT, "docs", "studies", f"{study}.csv")) as f:
        rows = list(csv.DictReader(f))
    keys = list(rows[0].keys())
    varied = keys[: keys.index("status")]
    return rows, varied


def main():
    table = []
    owner = {}  # case name -> (study, set) of the last study in SETS that swept it
    studies = [(study, which, key, study, None) for study, which, key in SETS]
    studies += [(study, None, key, None, refines) for study, key, refines in PEAKS]
    for source, which, key, study, refines in studies:
        spec = tomllib.load(open(os.path.join(STUDIES, f"{source}.toml"), "rb"))
        base = list(spec.get("set", []))
        if not os.path.exists(os.path.join(ROOT, "docs", "studies", f"{source}.csv")):
            print(f"no docs/studies/{source}.csv yet: run its sweep first", file=sys.stderr)
            continue
        rows, varied = rows_of(source)
        for row in rows:
            if row["status"] != "ok" or not row["eta_mean"]:
                continue
            overrides = base + [f"{k}={row[k]}" for k in varied]
            p = predict(source, overrides)
            cav = p["cavities"][0]
            if study is None:  # a peak refinement: the case's own study and set
                case = case_name(source, key, row) if key else refines
                row_study, row_set = owner[case]
            else:
                case = case_name(study, key, row)
                row_study, row_set = study, which
                owner[case] = (study, which)  # the last study of a case owns its refinements
            table.append(
                {
                    "study": row_study,
                    "source": source,
                    "set": row_set,
                    "case": case,
                    "amplitude_mm": float(row[AMPLITUDE]) * 1e3,
                    "eta_simulated": float(row["eta_mean"]),
                    "eta_stderr": float(row["eta_stderr"] or "nan"),
                    "regime": row["regime"],
                    "eta_model": p["eta"],
                    "eta_conforming": cav["eta_conforming"],
                    "eta_columns": cav.get("eta_columns", ""),
                    "uncertainty": p["uncertainty"],
                    "difference": p["eta"] - float(row["eta_mean"]),
                    "effective_gap_mm": cav["effective_gap"] * 1e3,
                    "predicted_peak_mm": cav["peak_amplitude"] * 1e3,
                }
            )
    # the simulated peak of each case: its largest eta on the swept grid
    cases = {}
    for r in table:
        cases.setdefault((r["study"], r["case"]), []).append(r)
    summary = []
    for (study, case), rs in cases.items():
        top = max(rs, key=lambda r: r["eta_simulated"])
        for r in rs:
            r["simulated_peak_mm"] = top["amplitude_mm"]
            r["side"] = "above" if r["amplitude_mm"] > top["amplitude_mm"] else "at-or-below"
        above = [abs(r["difference"]) for r in rs if r["side"] == "above"]
        below = [abs(r["difference"]) for r in rs if r["side"] != "above"]
        peak_error = rs[0]["predicted_peak_mm"] / top["amplitude_mm"] - 1.0
        # how far the simulation lies outside the two limits (where a cavity has both)
        def outside(r):
            if r["eta_columns"] == "":
                return float("nan")
            lo, hi = sorted([r["eta_conforming"], r["eta_columns"]])
            return max(0.0, lo - r["eta_simulated"], r["eta_simulated"] - hi)
        conforming = [abs(r["eta_conforming"] - r["eta_simulated"]) for r in rs if r["side"] == "above"]
        band = [outside(r) for r in rs if r["side"] == "above"]
        apart = [abs(r["eta_conforming"] - r["eta_columns"]) / 2 for r in rs
                 if r["side"] == "above" and r["eta_columns"] != ""]
        summary.append((rs[0]["set"], study, case, len(rs), max(above, default=float("nan")),
                        max(below, default=float("nan")), top["amplitude_mm"],
                        rs[0]["predicted_peak_mm"], peak_error, max(conforming, default=float("nan")),
                        max(band, default=float("nan")), max(apart, default=0.0)))
    out = os.path.join(ROOT, "docs", "studies", "model.csv")
    table.sort(key=lambda r: (list(cases).index((r["study"], r["case"])), r["amplitude_mm"]))
    cols = ["set", "study", "source", "case", "amplitude_mm", "eta_simulated", "eta_stderr", "regime",
            "eta_model", "eta_conforming", "eta_columns", "uncertainty", "difference", "side",
            "effective_gap_mm",
            "simulated_peak_mm", "predicted_peak_mm"]
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in table:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    print(f"wrote {out}: {len(table)} points")
    print("| set | case | points | max abs diff above the peak | at and below | simulated peak (mm) | predicted peak (mm) | peak error |")
    print("|---|---|---|---|---|---|---|---|")
    for s in summary:
        # two amplitudes (the fill study) locate no peak
        peak = f"{s[6]:.1f} | {s[7]:.1f} | {s[8]:+.0%}" if s[3] >= 5 else "- | - | -"
        print(f"| {s[0]} | {s[2]} | {s[3]} | {s[4]:.3f} | {s[5]:.3f} | {peak} |")
    print()
    print("Where the two limits lie further apart than the fit's spread (0.034) above the peak:")
    print("| set | case | half their difference, at most | the model | the conforming limit alone | outside the two limits |")
    print("|---|---|---|---|---|---|")
    for s in summary:
        if s[11] > 0.034:
            print(f"| {s[0]} | {s[2]} | {s[11]:.3f} | {s[4]:.4f} | {s[9]:.3f} | {s[10]:.3f} |")
    draw(cases)


def draw(cases):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no charts (pip install matplotlib)", file=sys.stderr)
        return
    outdir = os.path.join(ROOT, "docs", "model")
    os.makedirs(outdir, exist_ok=True)
    for (study, case), rs in cases.items():
        if len(rs) < 5:
            continue  # the fill study's two amplitudes per fill: in the table only
        fig, ax = plt.subplots(figsize=(6, 3.8))
        for i, (case, rs) in enumerate([(case, rs)]):
            rs = sorted(rs, key=lambda r: r["amplitude_mm"])
            a = [r["amplitude_mm"] for r in rs]
            c = f"C{i}"
            ax.errorbar(a, [r["eta_simulated"] for r in rs], yerr=[r["eta_stderr"] for r in rs],
                        fmt="o", color=c, ms=4, label=f"{case}: simulated")
            m = [r["eta_model"] for r in rs]
            u = [r["uncertainty"] for r in rs]
            ax.plot(a, m, "-", color=c, lw=1.2, label=f"{case}: model")
            ax.fill_between(a, [x - y for x, y in zip(m, u)], [x + y for x, y in zip(m, u)],
                            color=c, alpha=0.12)
            if any(r["eta_columns"] != "" and abs(r["eta_columns"] - r["eta_conforming"]) > 0.01
                   for r in rs):
                ax.plot(a, [r["eta_conforming"] for r in rs], "--", color="C1", lw=0.9,
                        label="limit: the lump conforms to each end")
                ax.plot(a, [r["eta_columns"] for r in rs], ":", color="C2", lw=1.1,
                        label="limit: grains keep their lines")
        ax.set_xlabel("drive amplitude A [mm]")
        ax.set_ylabel("efficiency eta")
        ax.set_ylim(0, 1.05)
        ax.set_title(f"{case} ({study}): model (line, band: its uncertainty; dashed: its limits), simulated (dots)",
                     fontsize=8)
        ax.legend(fontsize=7)
        fig.tight_layout()
        name = "".join(ch if ch.isalnum() or ch in "-." else "-" for ch in f"{study}-{case}")
        path = os.path.join(outdir, f"{name}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
