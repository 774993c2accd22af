#!/usr/bin/env python3
"""Plots of a VIO `coopnav mc` / `coopnav run` directory (summary.json + timeseries_msckf.csv):

  vio_fig1.png         like Zhu et al. (C-VIO, ICRA 2021) Fig. 1: the robots' true trajectories (square: start,
                       circle: end), and per robot the RMSE over runs of orientation (deg) and position (m) and the
                       ANEES of orientation and position over time with the two-sided 95 % chi-square bounds
                       (3 dof, M runs).
  vio_calibration.png  online calibration of robot 1 (only if estimated): error of the first run (solid) with its
                       +-3 sigma (dashed) for the time offset (ms), extrinsic rotation (deg) and translation (cm),
                       focal length and principal point (px); grey: RMSE over the runs.
Usage: plot_vio.py DIR
"""
import math
import os
import sys

import numpy as np

from plot_common import by_robot, chi2_bound_lines, mc_dir_main, plt, read_csv, save

COLORS = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown"]


def chi2_bounds(summary, rid):
    r = summary["robots"][str(rid)]
    return r["anees_bounds"]


def fig1(d, summary, series):
    robots = sorted(series)
    fig = plt.figure(figsize=(15, 3.3 * max(1, len(robots))))
    gs = fig.add_gridspec(len(robots), 5)
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    for i, rid in enumerate(robots):
        s = series[rid]
        c = COLORS[i % len(COLORS)]
        x, y, z = s["first_x_true"], s["first_y_true"], s["first_z_true"]
        ax3.plot(x, y, z, color=c, lw=0.8, label=f"robot {rid}")
        ax3.scatter([x[0]], [y[0]], [z[0]], marker="s", color=c, s=25)
        ax3.scatter([x[-1]], [y[-1]], [z[-1]], marker="o", color=c, s=25)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(fontsize=7)
    ax3.set_title("true trajectories", fontsize=9)
    runs = summary["runs"]
    for row, rid in enumerate(robots):
        s = series[rid]
        c = COLORS[row % len(COLORS)]
        r = summary["robots"][str(rid)]
        lo, hi = chi2_bounds(summary, rid)
        t = s["t"] - s["t"][0]
        panels = [
            ("ori_rmse_deg", "orientation RMSE [deg]", f"avg {r['ori_rmse_deg']:.3f} deg"),
            ("pos_rmse_m", "position RMSE [m]", f"avg {r['pos_rmse_m']:.3f} m"),
            ("anees_ori", "orientation NEES", f"avg {r['anees_ori']:.2f}"),
            ("anees_pos", "position NEES", f"avg {r['anees_pos']:.2f}"),
        ]
        for col, (key, label, note) in enumerate(panels):
            ax = fig.add_subplot(gs[row, col + 1])
            ax.plot(t, s[key], color=c, lw=0.9, label=f"MSCKF ({note})")
            if key.startswith("anees"):
                chi2_bound_lines(ax, lo, hi)
            ax.set_ylabel(f"robot {rid}: {label}", fontsize=8)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper left")
            if row == len(robots) - 1:
                ax.set_xlabel("t [s]")
    fig.suptitle(f"{summary['scenario']['name']}: independent MSCKF per robot (the C-VIO paper's OpenVINS baseline), "
                 f"RMSE and ANEES over {runs} run{'s' if runs != 1 else ''} (cf. Zhu et al. 2021, Fig. 1)")
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save(fig, os.path.join(d, "vio_fig1.png"))


def calibration(d, summary, series):
    rid = sorted(series)[0]
    s = series[rid]
    if not np.any(s["first_sigma_dt"] > 0) and not np.any(s["first_sigma_fx"] > 0) and not np.any(s["first_sigma_th_x"] > 0):
        return
    t = s["t"] - s["t"][0]
    deg = 180.0 / math.pi
    groups = [
        ("time offset [ms]", [("dt", 1e3)]),
        ("extrinsic rotation [deg]", [("th_x", deg), ("th_y", deg), ("th_z", deg)]),
        ("extrinsic translation [cm]", [("p_x", 100.0), ("p_y", 100.0), ("p_z", 100.0)]),
        ("focal length [px]", [("fx", 1.0), ("fy", 1.0)]),
        ("principal point [px]", [("cx", 1.0), ("cy", 1.0)]),
    ]
    fig, axes = plt.subplots(len(groups), 1, figsize=(10, 2.3 * len(groups)), sharex=True)
    for ax, (label, params) in zip(axes, groups):
        for i, (p, scale) in enumerate(params):
            c = COLORS[i]
            e, sg = s[f"first_err_{p}"] * scale, s[f"first_sigma_{p}"] * scale
            ax.plot(t, e, color=c, lw=1.0, label=f"{p}: error (run 1)")
            ax.plot(t, 3 * sg, color=c, lw=0.8, ls="--", label=f"{p}: \u00b13\u03c3")
            ax.plot(t, -3 * sg, color=c, lw=0.8, ls="--")
            if summary["runs"] > 1:
                ax.plot(t, s[f"rmse_{p}"] * scale, color=c, lw=0.6, alpha=0.5, ls=":", label=f"{p}: RMSE over runs")
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=3, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{summary['scenario']['name']}: online calibration of robot {rid} "
                 f"({summary['runs']} run{'s' if summary['runs'] != 1 else ''})")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    save(fig, os.path.join(d, "vio_calibration.png"))


def plot_all(d, summary):
    series = by_robot(read_csv(os.path.join(d, summary.get("timeseries", "timeseries_msckf.csv"))))
    fig1(d, summary, series)
    calibration(d, summary, series)


if __name__ == "__main__":
    sys.exit(mc_dir_main(__doc__, plot_all))
