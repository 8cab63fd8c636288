"""One line of bench/wall_view/run.sh: PIV of the renders (piv.h5, strain_piv.h5)
against the DEM truth (frames/truth.h5, strain_truth.h5) on the same grid."""
import sys

import h5py
import numpy as np

label, d, t0, t1 = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])


def pairs(path):
    f = h5py.File(path, "r")
    keys = sorted(k for k in f["pairs"] if "complete" in f["pairs"][k].attrs)
    u = np.array([f["pairs"][k]["u"][()] for k in keys])
    v = np.array([f["pairs"][k]["v"][()] for k in keys])
    ok = np.array([f["pairs"][k]["valid"][()] for k in keys]) > 0
    return f["grid/x"][()], f["grid/y"][()], u, v, ok, f.attrs


tx, ty, tu, tv, tok, ta = pairs(d + "/frames/truth.h5")
px, py, pu, pv, pok, _ = pairs(d + "/piv.h5")
if len(tx) != len(px) or len(ty) != len(py) or np.abs(tx - px).max() > 1e-6 or np.abs(ty - py).max() > 1e-6:
    sys.exit("grids differ: truth %dx%d, piv %dx%d" % (len(tx), len(ty), len(px), len(py)))
both = tok & pok
err = np.sqrt((pu - tu) ** 2 + (pv - tv) ** 2)[both]
rms = np.sqrt(np.mean(err**2))
mag = np.sqrt(np.mean((tu**2 + tv**2)[both]))
bd_px = 2.0 / ta["mm_per_px"]  # a 2 mm bead in px
s_t, s_p = h5py.File(d + "/strain_truth.h5", "r"), h5py.File(d + "/strain_piv.h5", "r")
gt, gp = s_t["shear_zone/abs_dvxdy"][()], s_p["shear_zone/abs_dvxdy"][()]
m = np.isfinite(gt) & np.isfinite(gp)
g_err = np.sqrt(np.mean((gp[m] - gt[m]) ** 2)) / np.nanmax(gt)
peak = np.nanmax(gp) / np.nanmax(gt) - 1
widths = []
for lv in ("p30", "p50", "p70", "p90"):
    wt = s_t["shear_zone/" + lv].attrs["mean_width"]
    wp = s_p["shear_zone/" + lv].attrs["mean_width"]
    widths.append("%s %+.1f px (%+.2f b_d)" % (lv[1:], wp - wt, (wp - wt) / bd_px))
n_pairs = tu.shape[0]
print(
    "%-32s vectors %6d  rms error %.4f px (truth rms %.3f px)  |dVx/dy| rms error %.3f of max, peak %+.1f %%"
    "  widths PIV - truth: %s  PIV %.3f s/pair"
    % (label, both.sum(), rms, mag, g_err, 100 * peak, ", ".join(widths), (t1 - t0) / max(1, n_pairs))
)
