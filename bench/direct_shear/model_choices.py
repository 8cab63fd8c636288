#!/usr/bin/env python3
"""The table of bench/direct_shear/model_choices.sh OUT (docs/dem.md, "Which model choice moves finding
(e)?"): each variant's mean +- std over its seeds, from each folder's summary.csv, as the docs' rows and as
OUT/model_choices.csv; then the test of finding (e), max dilatancy of N = 12 minus N = 1 (difference of
the means +- its standard error). usage: model_choices.py OUT"""
import csv
import math
import os
import sys

# Folder and label of each variant, in the table's order (model_choices.sh names the folders).
VARIANTS = {"ref": "reference (defaults)", "mu_r0": "`contact.mu_r=0`", "mu_r0.2": "`contact.mu_r=0.2`",
            "mu_r0.4": "`contact.mu_r=0.4`", "taps40": "`preparation.taps=40`",
            "fs0": "`preparation.friction_scale=0`", "theta30": "`links.theta_max_deg=30`"}
# summary.csv column and the decimals the docs give it.
FIGURES = [("packing_fraction", 3), ("peak_stress_ratio", 2), ("stress_ratio_at_0.2", 2), ("hardening", 2),
           ("max_dilatancy", 3), ("final_dilatancy", 2)]


def mean_std(values):
    """Mean, sample std (n - 1; NaN for one value) and count of the finite values."""
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return math.nan, math.nan, 0
    m = sum(v) / len(v)
    s = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else math.nan
    return m, s, len(v)


def main(root):
    runs = {}  # (variant, N) -> its seeds' summary rows
    for var in VARIANTS:
        p = os.path.join(root, var, "summary.csv")
        if os.path.exists(p):
            with open(p, newline="") as fh:
                for r in csv.DictReader(fh):
                    runs.setdefault((var, int(r["N"])), []).append(r)
    if not runs:
        sys.exit(f"model_choices.py: no summary.csv under {root}/<variant>/: run model_choices.sh {root} first")
    order = list(VARIANTS)
    records = []
    print("| variant (`--set`) | N | " + " | ".join(f for f, _ in FIGURES) + " | min per run |")
    print("|" + "---|" * (len(FIGURES) + 3))
    for (var, n), rs in sorted(runs.items(), key=lambda k: (order.index(k[0][0]), k[0][1])):
        rec, cells = {"variant": var, "N": n, "seeds": len(rs)}, []
        for f, dec in FIGURES:
            m, s, _ = mean_std([float(r[f]) for r in rs])
            rec[f + "_mean"], rec[f + "_std"] = m, s
            cells.append(f"{m:.{dec}f} ± {s:.{dec}f}")
        rec["wall_min_mean"] = sum(float(r["wall_s"]) for r in rs) / len(rs) / 60
        print(f"| {VARIANTS[var]} | {n} | " + " | ".join(cells) + f" | {rec['wall_min_mean']:.1f} |")
        records.append(rec)
    with open(os.path.join(root, "model_choices.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(records[0].keys()))
        w.writeheader()
        for r in records:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    print("\nmax dh/dd of N = 12 minus N = 1 (the test of (e), > 0 in the paper):")
    for var in order:
        beads, chains, note = runs.get((var, 1)), runs.get((var, 12)), ""
        if chains and not beads and var == "theta30":  # N = 1 has no links: theta_max cannot act
            beads, note = runs.get(("ref", 1)), " (N = 1 has no links: the reference's)"
        if not (beads and chains):
            continue
        m1, s1, k1 = mean_std([float(r["max_dilatancy"]) for r in beads])
        m2, s2, k2 = mean_std([float(r["max_dilatancy"]) for r in chains])
        print(f"- {VARIANTS[var]}: {m2 - m1:+.3f} ± {math.sqrt(s1 ** 2 / k1 + s2 ** 2 / k2):.3f}{note}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "model_choices")
