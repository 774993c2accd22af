#!/usr/bin/env python3
"""Where the orientation difference of coopnav and OpenVINS on the recorded streams comes from (issue 16).

Reads the errors.csv of each stream of `coopnav mc --dataset DIR --out OUT` (signed yaw about G-z and tilt, deg) and
prints, per stream: both filters' yaw error at T s, the spread after T of their difference (small: the two yaw
errors move in lockstep, driven by the gyro noise both integrate, which no camera update observes) against the
spread of their common part, and the yaw and tilt RMS before and after T.
Usage: stream_yaw.py OUT [T=30]   (standard library only)
"""
import csv
import math
import os
import sys


def rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan")


def sd(v):
    m = sum(v) / len(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / len(v))


def main():
    out, T = sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 30.0
    print(f"{'stream':22s} {'yaw@T c/o':>13s} {'sd(c-o)>T':>9s} {'sd(mean)>T':>10s} {'yaw<T c/o':>13s} "
          f"{'yaw>T c/o':>13s} {'tilt c/o':>13s}")
    for s in sorted(os.listdir(out)):
        path = os.path.join(out, s, "errors.csv")
        if not os.path.exists(path):
            continue
        rows = list(csv.DictReader(open(path)))
        if not rows or "openvins_yaw_deg" not in rows[0]:
            continue
        t0 = float(rows[0]["t"])
        t = [float(r["t"]) - t0 for r in rows]
        c = [float(r["coopnav_yaw_deg"]) for r in rows]
        o = [float(r["openvins_yaw_deg"]) for r in rows]
        ct = [float(r["coopnav_tilt_deg"]) for r in rows]
        ot = [float(r["openvins_tilt_deg"]) for r in rows]
        k = min(range(len(t)), key=lambda i: abs(t[i] - T))
        diff = [c[i] - o[i] for i in range(k, len(t))]
        mean = [(c[i] + o[i]) / 2 for i in range(k, len(t))]
        print(f"{s:22s} {c[k]:+6.2f}/{o[k]:+6.2f} {sd(diff):9.3f} {sd(mean):10.3f} {rms(c[:k]):6.3f}/{rms(o[:k]):6.3f} "
              f"{rms(c[k:]):6.3f}/{rms(o[k:]):6.3f} {rms(ct):6.3f}/{rms(ot):6.3f}")


if __name__ == "__main__":
    main()
