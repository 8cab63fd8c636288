#!/usr/bin/env python3
"""The table of bench/direct_shear/model_choices.sh OUT: each variant's mean +- std over the seeds
(from each folder's summary.csv), the docs' rows, OUT/model_choices.csv, and the test of finding (e):
max dilatancy of N = 12 minus N = 1. usage: model_choices.py OUT"""
import csv, math, os, sys
root = sys.argv[1] if len(sys.argv) > 1 else "model_choices"
variants = ["ref", "mu_r0", "mu_r0.2", "mu_r0.4", "taps40", "fs0", "theta30"]
figs = ["packing_fraction", "peak_stress_ratio", "stress_ratio_at_0.2", "hardening", "max_dilatancy", "final_dilatancy"]
def ms(v):
    v = [x for x in v if not math.isnan(x)]
    if not v: return float("nan"), float("nan"), 0
    m = sum(v) / len(v)
    s = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
    return m, s, len(v)
rows = {}
for var in variants:
    p = os.path.join(root, var, "summary.csv")
    if not os.path.exists(p): continue
    for r in csv.DictReader(open(p)):
        rows.setdefault((var, int(r["N"])), []).append(r)
print("| variant | N | seeds | " + " | ".join(figs) + " | wall s |")
print("|" + "---|" * (len(figs) + 4))
for (var, n), rs in sorted(rows.items(), key=lambda k: (variants.index(k[0][0]), k[0][1])):
    cells = []
    for f in figs:
        m, s, k = ms([float(r[f]) for r in rs])
        cells.append(f"{m:.3f} ± {s:.3f}" if k > 1 else f"{m:.3f}")
    wall = sum(float(r["wall_s"]) for r in rs) / len(rs)
    print(f"| {var} | {n} | {len(rs)} | " + " | ".join(cells) + f" | {wall:.0f} |")
print()
print("max dilatancy N=12 minus N=1 (difference of means, its standard error):")
for var in variants:
    a, b = rows.get((var, 1)), rows.get((var, 12))
    if not b: continue
    if not a and var == "theta30": a = rows.get(("ref", 1))
    if not a: continue
    m1, s1, k1 = ms([float(r["max_dilatancy"]) for r in a])
    m2, s2, k2 = ms([float(r["max_dilatancy"]) for r in b])
    se = math.sqrt((s1 ** 2 / k1 if k1 > 1 else 0) + (s2 ** 2 / k2 if k2 > 1 else 0))
    print(f"  {var}: {m2 - m1:+.3f} ± {se:.3f}  (N=1 {m1:.3f}, N=12 {m2:.3f})")

# The docs' rows and the CSV.
label = {"ref": "reference (defaults)", "mu_r0": "`contact.mu_r=0`", "mu_r0.2": "`contact.mu_r=0.2`",
         "mu_r0.4": "`contact.mu_r=0.4`", "taps40": "`preparation.taps=40`",
         "fs0": "`preparation.friction_scale=0`", "theta30": "`links.theta_max_deg=30`"}
out_rows, csv_rows = [], []
dfig = ["packing_fraction", "peak_stress_ratio", "stress_ratio_at_0.2", "hardening", "max_dilatancy", "final_dilatancy"]
for (var, n), rs in sorted(rows.items(), key=lambda k: (variants.index(k[0][0]), k[0][1])):
    cells, rec = [], {"variant": var, "N": n, "seeds": len(rs)}
    for f in dfig:
        m, s, k = ms([float(r[f]) for r in rs])
        rec[f + "_mean"], rec[f + "_std"] = m, s
        cells.append(f"{m:.3f} ± {s:.3f}" if f == "packing_fraction" else f"{m:.2f} ± {s:.2f}" if f != "max_dilatancy" else f"{m:.3f} ± {s:.3f}")
    wall = sum(float(r["wall_s"]) for r in rs) / len(rs) / 60
    rec["wall_min_mean"] = wall
    out_rows.append(f"| {label[var]} | {n} | " + " | ".join(cells) + f" | {wall:.1f} |")
    csv_rows.append(rec)
print()
print("\n".join(out_rows))
with open(os.path.join(root, "model_choices.csv"), "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=list(csv_rows[0].keys()))
    w.writeheader()
    for r in csv_rows: w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
diffs = []
for var in variants:
    a, b = rows.get((var, 1)), rows.get((var, 12))
    if not b: continue
    note = ""
    if not a and var == "theta30": a = rows.get(("ref", 1)); note = " (N = 1 has no links: the reference's)"
    if not a: continue
    m1, s1, k1 = ms([float(r["max_dilatancy"]) for r in a])
    m2, s2, k2 = ms([float(r["max_dilatancy"]) for r in b])
    se = math.sqrt(s1 ** 2 / k1 + s2 ** 2 / k2)
    diffs.append(f"- {label[var]}: {m2 - m1:+.3f} ± {se:.3f}{note}")
print()
print("max dh/dd of N = 12 minus N = 1 (the test of (e), > 0 in the paper):")
print("\n".join(diffs))
