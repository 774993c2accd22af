#!/usr/bin/env python3
"""Team of N coopnav-agent processes over Fast DDS on this host: lockstep step rate and CPU per agent.

For every N and pace it writes a scenario with N robots (the same as bench_support.hpp scenario_yaml: random
walks, robot 1 -> 2 relative pose and robot N/2 -> N/2+1 range every step, robot 1 absolute position every
second), runs `coopnav run SCENARIO --algorithm ALG --pace P --no-plots` and reports
  steps/s   = K / (the agents' mean wall_time_s from traffic.json, which includes start-up and discovery)
  cpu/agent = (user + sys CPU of every descendant process, getrusage(RUSAGE_CHILDREN)) / N
  cpu %     = cpu/agent / wall time of the run
Plain python3. usage:
  dds_scale.py --bin BUILD/bin [--sizes 3,8,16,32] [--algorithm imdcl_alt] [--pace 0] [--steps 100] [--dt 0.1]
"""
import argparse
import glob
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time


def scenario_yaml(n, duration, dt):
    out = ["name: bench_%drobots" % n, "seed: 7", "dt: %g" % dt, "duration: %g" % duration,
           "initial_estimate: sampled", "robots:"]
    for i in range(1, n + 1):
        a = 360.0 * i / n
        r = 10.0 + 0.01 * i
        out += [
            "  - id: %d" % i,
            "    initial_pose: {x: %.6f, y: %.6f, heading_deg: %.6f}" % (
                r * math.cos(math.radians(a)), r * math.sin(math.radians(a)), a + 90),
            "    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 1.0}",
            "    motion: {type: random_walk, speed: 0.3, max_turn_rate_deg: 20, change_every: 2.0,",
            "             box: {x_min: -30, x_max: 30, y_min: -30, y_max: 30}}",
            "    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 1.0}",
            "    measurement_noise:",
            "      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.0}",
            "      range: {range: 0.05}",
            "      absolute_position: {x: 0.2, y: 0.2}",
        ]
    m = max(n // 2, 2)
    mt = m + 1 if m + 1 <= n else 1
    out += ["schedule:",
            "  - {observer: 1, kind: relative_pose, target: 2}",
            "  - {observer: %d, kind: range, target: %d}" % (m, mt if mt != m else 1),
            "  - {observer: 1, kind: absolute_position, period: 1.0}"]
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--sizes", default="3,8,16,32")
    ap.add_argument("--algorithm", default="imdcl_alt")
    ap.add_argument("--pace", type=float, default=0.0)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--timeout", type=int, default=600)
    ap.add_argument("--keep", default="")
    args = ap.parse_args()
    coopnav = os.path.join(args.bin, "coopnav")
    print("| N | algorithm | pace | steps | run wall s | agent wall s (mean) | steps/s | CPU s/agent | CPU %/agent | load before |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in [int(s) for s in args.sizes.split(",")]:
        work = args.keep or tempfile.mkdtemp(prefix="coopnav_dds_")
        os.makedirs(work, exist_ok=True)
        scen = os.path.join(work, "bench_%d.yaml" % n)
        with open(scen, "w") as f:
            f.write(scenario_yaml(n, args.steps * args.dt, args.dt))
        out = os.path.join(work, "run_%d_%s_%g" % (n, args.algorithm, args.pace))
        load = open("/proc/loadavg").read().split()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.monotonic()
        p = subprocess.run([coopnav, "run", scen, "--algorithm", args.algorithm, "--pace", str(args.pace),
                            "--no-plots", "--out", out, "--timeout", str(args.timeout)],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        wall = time.monotonic() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        walls, steps = [], []
        for tj in glob.glob(os.path.join(out, "**", "traffic.json"), recursive=True):
            with open(tj) as f:
                t = json.load(f)
            walls.append(t.get("wall_time_s", float("nan")))
            steps.append(t.get("steps_completed", 0))
        if p.returncode != 0 or len(walls) != n:
            print("| %d | %s | %g | FAILED rc=%d (%d traffic.json) | %.1f | | | | | %s |" % (
                n, args.algorithm, args.pace, p.returncode, len(walls), wall, load))
            sys.stderr.write(p.stdout[-3000:])
            continue
        aw = sum(walls) / len(walls)
        k = min(steps)
        print("| %d | %s | %g | %d | %.2f | %.2f | %.1f | %.3f | %.1f | %s |" % (
            n, args.algorithm, args.pace, k, wall, aw, k / aw, cpu / n, 100.0 * cpu / n / wall, load))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
