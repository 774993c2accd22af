#!/usr/bin/env python3
"""Figure docs/vio/vio_mh05_hover.png from the CSV of tests/vio/test_vio_hover.cpp:
  COOPNAV_VIO_HOVER_RUNS=50 COOPNAV_VIO_HOVER_CSV=/tmp/hover.csv build/bin/test_vio_hover
  /usr/bin/python3 docs/vio/plot_hover.py /tmp/hover.csv docs/vio/vio_mh05_hover.png 50
"""
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

csv, png = sys.argv[1], sys.argv[2]
runs = int(sys.argv[3]) if len(sys.argv) > 3 else 10
d = np.genfromtxt(csv, delimiter=",", names=True)
try:
    from scipy.stats import chi2
    lo, hi = chi2.ppf(0.025, 3 * runs) / runs, chi2.ppf(0.975, 3 * runs) / runs
except ImportError:
    lo = hi = None
fig, ax = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
for a in ax:
    a.axvspan(12.0, 19.3, color="0.9", label="hover (< 5 mm/s)")
ax[0].semilogy(d["t"], d["anees_pos"], "C3", label="MSCKF as is (FEJ, Table I)")
ax[0].semilogy(d["t"], d["exact_anees_pos"], "C0", label="same features, (19) linearized at the truth")
if lo is not None:
    ax[0].axhline(lo, color="k", ls=":", lw=0.8)
    ax[0].axhline(hi, color="k", ls=":", lw=0.8, label="95 % bounds")
ax[0].set_ylabel("position ANEES")
ax[0].legend(fontsize=8, loc="upper left")
ax[1].plot(d["t"], d["rmse_pos"], "C3", label="RMSE, as is")
ax[1].plot(d["t"], d["sigma_pos"], "C3--", label="mean sigma, as is")
ax[1].plot(d["t"], d["exact_rmse_pos"], "C0", label="RMSE, (19) at the truth")
ax[1].plot(d["t"], d["exact_sigma_pos"], "C0--", label="mean sigma, (19) at the truth")
ax[1].set_ylabel("position m")
ax[1].set_xlabel("time s (spline clock)")
ax[1].legend(fontsize=8, loc="upper left")
fig.suptitle(f"MH_05, {runs} runs, no ZUPT, calibration fixed")
fig.tight_layout()
fig.savefig(png, dpi=110)
