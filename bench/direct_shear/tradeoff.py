#!/usr/bin/env python3
"""The direct shear speed-accuracy table from the runs of bench/direct_shear/tradeoff.sh.

usage: tradeoff.py OUT   (OUT holds one sweep folder per variant; "reference" has several seeds)

For each variant: minutes per run (whole protocol, from the run's summary.json), and the deviation
of its eta(gamma) and dilatancy(gamma) from the reference seeds' mean curve, over gamma in
[0.02, 0.2], in units of the reference seeds' scatter (their sample std at each gamma, rms over
gamma). A reference seed against the mean of the other seeds gives the yardstick's own size: a
variant within about that is as good as another seed. Needs h5py (Debian python3-h5py).
"""
import glob
import json
import os
import sys

import h5py
import numpy as np

GAMMA = np.linspace(0.02, 0.2, 91)


def load(path):
    s = h5py.File(path, "r")["direct_shear/series"][()]
    g = s["shear_strain"]
    keep = g > 0
    summary = json.load(open(path[:-3] + ".summary.json"))
    return {
        "eta": np.interp(GAMMA, g[keep], s["stress_ratio"][keep]),
        "dil": np.interp(GAMMA, g[keep], s["dilatancy"][keep]),
        "minutes": summary["wall_s"] / 60.0,
        "steps": summary["steps"],
        "peak": summary["peak_stress_ratio"],
        "final_strain": summary["final_strain"],
    }


def runs(folder):
    out = []
    for p in sorted(glob.glob(os.path.join(folder, "N*kPa*.h5"))):
        if os.path.exists(p[:-3] + ".summary.json"):
            out.append(load(p))
    return out


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    top = sys.argv[1]
    ref = runs(os.path.join(top, "reference"))
    if len(ref) < 2:
        sys.exit(f"tradeoff.py: {top}/reference needs at least 2 finished seeds, has {len(ref)}")
    eta = np.array([r["eta"] for r in ref])
    dil = np.array([r["dil"] for r in ref])
    mean_eta, mean_dil = eta.mean(0), dil.mean(0)
    s_eta = np.sqrt(np.mean(eta.std(0, ddof=1) ** 2))
    s_dil = np.sqrt(np.mean(dil.std(0, ddof=1) ** 2))
    ref_min = np.mean([r["minutes"] for r in ref])

    def dev(curve, mean, scale):
        return np.sqrt(np.mean((curve - mean) ** 2)) / scale

    print(f"reference: {len(ref)} seeds, {ref_min:.1f} min per run; seed scatter (rms over gamma of the std): "
          f"eta {s_eta:.3f}, dilatancy {s_dil:.3f}")
    print("| settings | min per run | speed-up | steps | peak eta | eta(0.2) | deviation of eta(gamma) | "
          "deviation of dilatancy(gamma) |")
    print("|---|---|---|---|---|---|---|---|")
    for k, r in enumerate(ref):
        others = [i for i in range(len(ref)) if i != k]
        m_e, m_d = eta[others].mean(0), dil[others].mean(0)
        print(f"| reference, seed {k + 1} (against the other seeds) | {r['minutes']:.1f} | 1.00 | {r['steps']} | "
              f"{r['peak']:.3f} | {r['eta'][-1]:.3f} | {dev(r['eta'], m_e, s_eta):.2f} | "
              f"{dev(r['dil'], m_d, s_dil):.2f} |")
    for folder in sorted(glob.glob(os.path.join(top, "*"))):
        name = os.path.basename(folder)
        if name == "reference" or not os.path.isdir(folder):
            continue
        for r in runs(folder):
            print(f"| {name} | {r['minutes']:.1f} | {ref_min / r['minutes']:.2f} | {r['steps']} | {r['peak']:.3f} | "
                  f"{r['eta'][-1]:.3f} | {dev(r['eta'], mean_eta, s_eta):.2f} | "
                  f"{dev(r['dil'], mean_dil, s_dil):.2f} |")


if __name__ == "__main__":
    main()
