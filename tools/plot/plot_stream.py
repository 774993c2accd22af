#!/usr/bin/env python3
"""Plots of a recorded OpenVINS stream run by `coopnav run --dataset STREAM` (summary.json + errors.csv):

  stream_errors.png  per axis, the orientation error (deg, IMU frame, the filters' dtheta) and the position error
                     (m, global frame) of coopnav (red) and OpenVINS (blue) against time, each with its +-3 sigma
                     (dashed), and the NEES of both with the 95 % chi-square bounds of one run (3 dof).
Usage: plot_stream.py DIR
"""
import math
import sys

import numpy as np

from plot_common import chi2_bound_lines, mc_dir_main, plt, read_csv, save

WHO = [("coopnav", "tab:red"), ("openvins", "tab:blue")]


def plot(d, summary):
    e = read_csv(f"{d}/errors.csv")
    t = e["t"] - e["t"][0]
    fig, axes = plt.subplots(3, 3, figsize=(15, 9.5), sharex=True)
    for col, axis in enumerate("xyz"):
        for row, (q, s, scale, unit) in enumerate([("eth", "sth", 180.0 / math.pi, "deg"), ("ep", "sp", 1.0, "m")]):
            ax = axes[row][col]
            for who, color in WHO:
                if f"{who}_{q}{axis}" not in e:
                    continue
                ax.plot(t, scale * e[f"{who}_{q}{axis}"], color=color, lw=0.7, label=who)
                ax.plot(t, 3 * scale * e[f"{who}_{s}{axis}"], color=color, lw=0.6, ls="--")
                ax.plot(t, -3 * scale * e[f"{who}_{s}{axis}"], color=color, lw=0.6, ls="--")
            ax.set_ylabel(f"{'orientation' if q == 'eth' else 'position'} {axis} [{unit}]")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    lo, hi = summary["coopnav"]["anees_bounds"]
    for col, (k, name) in enumerate([("nees_ori", "orientation"), ("nees_pos", "position")]):
        ax = axes[2][col]
        for who, color in WHO:
            if f"{who}_{k}" in e:
                ax.semilogy(t, np.maximum(e[f"{who}_{k}"], 1e-3), color=color, lw=0.6, label=who)
        chi2_bound_lines(ax, lo, hi)
        ax.set_ylabel(f"NEES {name} (3 dof)")
        ax.grid(alpha=0.3)
    axes[2][0].legend(fontsize=8)
    axes[2][2].axis("off")
    c, o = summary["coopnav"], summary.get("openvins")
    text = f"{summary['stream']}: coopnav {c['ori_rmse_deg']:.3f} deg / {c['pos_rmse_m']:.3f} m, ANEES " \
           f"{c['anees_ori']:.2f} / {c['anees_pos']:.2f}, {c['ms_per_frame']:.2f} ms/frame"
    if o:
        text += f"\nOpenVINS {o['ori_rmse_deg']:.3f} deg / {o['pos_rmse_m']:.3f} m, ANEES {o['anees_ori']:.2f} / " \
                f"{o['anees_pos']:.2f}" + (f", {o['ms_per_frame']:.2f} ms/frame" if "ms_per_frame" in o else "")
    fig.suptitle(text, fontsize=10, family="monospace")
    for ax in [axes[1][2], axes[2][0], axes[2][1]]:
        ax.set_xlabel("t [s]")
        ax.xaxis.set_tick_params(labelbottom=True)
    fig.tight_layout()
    save(fig, f"{d}/stream_errors.png")


if __name__ == "__main__":
    sys.exit(mc_dir_main(__doc__, plot))
