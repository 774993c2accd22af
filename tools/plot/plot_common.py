"""Shared helpers of the coopnav plot scripts (matplotlib, Agg backend)."""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    """A CSV with a header line as a dict column -> numpy array (floats)."""
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    data = np.atleast_1d(data)
    return {name: np.asarray(data[name]) for name in data.dtype.names}


def by_robot(ts):
    """A time series with a 'robot' column split into {robot id: {column: array}} (ascending ids)."""
    robots = sorted(set(int(r) for r in ts["robot"]))
    return {r: {k: v[ts["robot"] == r] for k, v in ts.items()} for r in robots}


def chi2_bound_lines(ax, lo, hi):
    """The two-sided 95 % chi-square bounds of an ANEES (dashed, labelled) and its expectation 3 (dotted)."""
    ax.axhline(lo, color="gray", ls="--", lw=0.8, label=f"95 % bounds [{lo:.2f}, {hi:.2f}]")
    ax.axhline(hi, color="gray", ls="--", lw=0.8)
    ax.axhline(3.0, color="gray", ls=":", lw=0.6)


def mc_dir_main(doc, plot):
    """main() of a script `NAME.py DIR` over a Monte Carlo directory: plot(DIR, summary.json) or the usage (2)."""
    if len(sys.argv) != 2:
        print(doc)
        return 2
    d = sys.argv[1]
    with open(os.path.join(d, "summary.json")) as f:
        summary = json.load(f)
    plot(d, summary)
    return 0


def schedule_marks(ax, schedule, duration, with_labels=True):
    """Vertical lines at the measurement-schedule changes ('a->b' as in Kia Fig. 3; 'a->a' absolute)."""
    if not schedule:
        return
    for e in schedule:
        start, end = e["from"], e["to"] if e.get("to") is not None else duration
        targets = e.get("targets") or []
        absolute = not targets
        alt = e.get("alternate_every")
        segments = []
        if alt and targets:
            t, i = start, 0
            while t < end:
                segments.append((t, min(t + alt, end), targets[i % len(targets)]))
                t += alt
                i += 1
        else:
            segments.append((start, end, ",".join(str(t) for t in targets)))
        for (a, b, tgt) in segments:
            for x in (a, b):
                ax.axvline(x, color="tab:blue", lw=0.6, alpha=0.6)
            if with_labels:
                label = f"{e['observer']}\u2192{e['observer'] if absolute else tgt}"
                ax.text(0.5 * (a + b), 0.98, label, ha="center", va="top", fontsize=7, color="tab:blue",
                        transform=ax.get_xaxis_transform())


def save(fig, path):
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"plot: {path}")
