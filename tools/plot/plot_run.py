#!/usr/bin/env python3
"""Plots of one run directory, from RUN/eval/agent_<id>_errors.csv (written by `coopnav eval`):

  plots/trajectories.png  like Kia et al. 2016 Fig. 4: true trajectories (gray), estimates (red), 3 sigma position
                          ellipses every few seconds.
  plots/errors.png        error (solid) and +-3 sigma (dashed) of x, y, heading over time per robot
                          (like Kia et al. 2016 Fig. 3, one algorithm).
  plots/nees.png          NEES per step (dof 3) with its two-sided 95 % chi-square bounds.
Usage: plot_run.py RUN_DIR
"""
import glob
import json
import os
import re
import sys

import numpy as np
from matplotlib.patches import Ellipse

from plot_common import plt, read_csv, save


def ellipse(ax, x, y, pxx, pxy, pyy, n_sigma=3.0, **kw):
    w, v = np.linalg.eigh(np.array([[pxx, pxy], [pxy, pyy]]))
    w = np.maximum(w, 0.0)
    angle = np.degrees(np.arctan2(v[1, 1], v[0, 1]))
    ax.add_patch(Ellipse((x, y), 2 * n_sigma * np.sqrt(w[1]), 2 * n_sigma * np.sqrt(w[0]), angle=angle,
                         fill=False, **kw))


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    run = sys.argv[1]
    files = glob.glob(os.path.join(run, "eval", "agent_*_errors.csv"))
    robots = {}
    for f in files:
        m = re.search(r"agent_(\d+)_errors\.csv$", f)
        if m:
            robots[int(m.group(1))] = read_csv(f)
    if not robots:
        print(f"plot_run.py: no {run}/eval/agent_*_errors.csv (run `coopnav eval` first)", file=sys.stderr)
        return 1
    ids = sorted(robots)
    title = os.path.basename(os.path.normpath(run))
    summary_path = os.path.join(run, "summary.json")
    if os.path.exists(summary_path):
        try:
            with open(summary_path) as f:
                s = json.load(f)
            sc = s.get("scenario")
            if isinstance(sc, dict):
                title = sc.get("name", title)
            elif isinstance(sc, str) and sc:
                title = sc
            if s.get("algorithm"):
                title += f", {s['algorithm']}"
        except (ValueError, OSError):
            pass
    out = os.path.join(run, "plots")
    os.makedirs(out, exist_ok=True)

    # Trajectories with 3 sigma ellipses (Fig. 4).
    fig, ax = plt.subplots(figsize=(8, 8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, rid in enumerate(ids):
        d = robots[rid]
        ax.plot(d["x_true"], d["y_true"], color="0.6", lw=2.5, label="ground truth" if i == 0 else None)
        ax.plot(d["x"], d["y"], color="tab:red", lw=1.0, label="estimate" if i == 0 else None)
        t = d["t"]
        span = t[-1] - t[0] if len(t) > 1 else 1.0
        every = max(span / 15.0, 1e-9)
        next_t = t[0]
        first = True
        for k in range(len(t)):
            if t[k] + 1e-9 >= next_t:
                ellipse(ax, d["x"][k], d["y"][k], d["P_xx"][k], d["P_xy"][k], d["P_yy"][k], color=colors[i % 10],
                        lw=0.9, label=f"robot {rid}: 3\u03c3 every {every:.0f} s" if first else None)
                first = False
                next_t += every
        ax.annotate(f"{rid}", (d["x_true"][0], d["y_true"][0]), fontsize=10, weight="bold")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"Like Kia et al. 2016 Fig. 4 \u2014 trajectories vs truth, 3\u03c3 position ellipses\n{title}")
    fig.tight_layout()
    save(fig, os.path.join(out, "trajectories.png"))

    # Errors and +-3 sigma over time (Fig. 3 style).
    comps = [("err_x", "sigma_x", "x error [m]"), ("err_y", "sigma_y", "y error [m]"),
             ("err_heading_deg", "sigma_heading_deg", "heading error [deg]")]
    fig, axes = plt.subplots(len(ids), 3, figsize=(14, 2.6 * len(ids)), sharex=True, squeeze=False)
    for row, rid in enumerate(ids):
        d = robots[rid]
        for col, (e, s, label) in enumerate(comps):
            ax = axes[row][col]
            ax.plot(d["t"], d[e], color="tab:red", lw=1.0, label="error (truth \u2212 estimate)")
            ax.plot(d["t"], 3 * d[s], color="tab:red", lw=0.8, ls="--", label="\u00b13\u03c3")
            ax.plot(d["t"], -3 * d[s], color="tab:red", lw=0.8, ls="--")
            ax.set_ylabel(f"robot {rid}: {label}", fontsize=8)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0][0].legend(fontsize=8, loc="upper left")
    fig.suptitle(f"Like Kia et al. 2016 Fig. 3 \u2014 estimation error and \u00b13\u03c3 bounds\n{title}")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    save(fig, os.path.join(out, "errors.png"))

    # NEES per step.
    lo, hi = 0.2158, 9.3484  # chi2_3 at 0.025 and 0.975
    fig, axes = plt.subplots(len(ids), 1, figsize=(9, 2.4 * len(ids)), sharex=True, squeeze=False)
    for row, rid in enumerate(ids):
        d = robots[rid]
        ax = axes[row][0]
        ax.plot(d["t"], np.maximum(d["nees"], 1e-6), color="tab:red", lw=0.8, label="NEES")
        ax.axhline(lo, color="gray", ls="--", lw=0.8, label="95 % bounds of one step")
        ax.axhline(hi, color="gray", ls="--", lw=0.8)
        ax.axhline(np.mean(d["nees"]), color="black", lw=0.8, ls=":", label=f"mean {np.mean(d['nees']):.2f}")
        ax.set_yscale("log")
        ax.set_ylabel(f"robot {rid}: NEES")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"NEES of the pose (dof 3) per step\n{title}")
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save(fig, os.path.join(out, "nees.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
