#!/usr/bin/env python3
"""Kill soak: SIGKILL a random agent of an 8-process team, again and again, and count the survivors that abort.

Every run is `coopnav run` of random_8robots (8 agents, IMDCL, no robot leaving) paced in real time x PACE,
under a fault plan of KILLS_PER_RUN cycles, each: SIGKILL of a random agent once it completed step s, and
its restart (--resume: it asks the team to admit it again) once the slowest running agent completed s + R;
the next kill GAP steps later. So the team is 8 processes again before every kill, and every kill is
survived by the 7 others. A run counts
  aborts   processes that died of a signal the plan did not send (Fast DDS 2.9.1's PDP.cpp:1140 assertion is
           SIGABRT) or whose logs hold an assertion message
  failures runs that did not end with every process exiting 0 (except the ones killed), or where an agent
           did not complete every step of the scenario (the team did not go on)
Plain python3. usage:
  kill_soak.py --bin BUILD/bin [--kills 200] [--per-run 20] [--pace 2] [--restart-after 10] [--gap 80] [--seed 1] [--out DIR] [--json FILE]
exits 1 if any survivor aborted or any run failed.
"""
import argparse
import glob
import json
import os
import random
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = os.path.join(HERE, "..", "configs", "scenarios", "random_8robots.yaml")
ROBOTS = list(range(1, 9))


def scenario_text(duration_s):
    text = open(SCENARIO).read()
    text = re.sub(r"\nduration: 60\n", "\nduration: %d\n" % duration_s, text, count=1)
    text = re.sub(r"\n\s*leave_at: 30[^\n]*", "", text)  # robot 8 stays: the team is 8 throughout
    return text


def plan_text(rng, kills, first, restart_after, gap):
    lines = ["name: kill_soak", "description: %d SIGKILLs of random agents, each restarted" % kills, "events:"]
    for k in range(kills):
        victim = rng.choice(ROBOTS)
        s = first + k * gap
        lines.append("  - {at_step: %d, action: kill, agent: %d}" % (s, victim))
        lines.append("  - {at_step: %d, action: restart, agent: %d}" % (s + restart_after, victim))
    return "\n".join(lines) + "\n"


def state_steps(path):
    """Last step in a state.csv (its second column), -1 if absent or empty."""
    try:
        with open(path) as f:
            last = None
            for last in f:
                pass
        return int(float(last.split(",")[1])) if last and not last.startswith("t") else -1
    except (OSError, ValueError, IndexError):
        return -1


def one_run(args, index, rng, out):
    kills = args.per_run
    first, restart_after, gap = 60, args.restart_after, args.gap
    steps = first + kills * gap + 60
    duration = (steps + 9) // 10  # dt 0.1
    run_dir = os.path.join(out, "run%03d" % index)
    os.makedirs(run_dir, exist_ok=True)
    scen = os.path.join(run_dir, "scenario.yaml")
    plan = os.path.join(run_dir, "plan.yaml")
    with open(scen, "w") as f:
        f.write(scenario_text(duration))
    with open(plan, "w") as f:
        f.write(plan_text(rng, kills, first, restart_after, gap))
    cmd = [os.path.join(args.bin, "coopnav"), "run", scen, "--algorithms", "imdcl", "--no-plots", "--pace",
           str(args.pace), "--fault-plan", plan, "--out", os.path.join(run_dir, "run"), "--domain",
           str(1 + (os.getpid() * 7 + index) % 230), "--agent-log-level", "info",
           "--timeout", str(int(steps / 10 / args.pace + 120))]
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.time() - t0
    with open(os.path.join(run_dir, "coopnav_run.log"), "w") as f:
        f.write(p.stdout)
    run = os.path.join(run_dir, "run")
    summary = {}
    try:
        with open(os.path.join(run, "summary.json")) as f:
            summary = json.load(f)
    except (OSError, ValueError):
        pass
    procs = summary.get("processes", {})
    fired = sum(1 for e in summary.get("fault_plan", {}).get("log", []) if e.get("action") == "kill" and e.get("ok"))
    aborted = sorted(n for n, q in procs.items() if q.get("exit_code", 0) < 0 and not q.get("killed_by_plan"))
    asserted = []
    for log in glob.glob(os.path.join(run, "**", "*.log"), recursive=True):
        with open(log, errors="replace") as f:
            text = f.read()
        if "Assertion" in text or "check_remote_participant_liveliness" in text:
            asserted.append(os.path.relpath(log, run))
    last = {r: state_steps(os.path.join(run, "agent_%d" % r, "state.csv")) for r in ROBOTS}
    went_on = all(v >= steps - 1 for v in last.values())
    ok = p.returncode == 0 and not aborted and not asserted and went_on and fired == kills
    return {"run": index, "kills": fired, "planned_kills": kills, "aborted": aborted, "assertion_logs": asserted,
            "exit": p.returncode, "last_steps": last, "steps": steps, "team_went_on": went_on, "ok": ok,
            "wall_s": round(wall, 1), "dir": run_dir}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True, help="the build's bin directory (coopnav, coopnav-agent)")
    ap.add_argument("--kills", type=int, default=200)
    ap.add_argument("--per-run", type=int, default=20)
    ap.add_argument("--pace", type=float, default=2.0)
    ap.add_argument("--restart-after", type=int, default=10, help="steps from a kill to its restart")
    ap.add_argument("--gap", type=int, default=80, help="steps from one kill to the next")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="kill_soak_")
    rng = random.Random(args.seed)
    rows, done, index = [], 0, 0
    while done < args.kills:
        args.per_run = min(args.per_run, args.kills - done)
        r = one_run(args, index, rng, out)
        rows.append(r)
        done += max(r["kills"], 1)  # a run that never killed still counts one, so the loop ends
        index += 1
        print("run %3d: %2d kills, survivors aborted %d %s, team went on %s, exit %d, %.0f s%s" % (
            r["run"], r["kills"], len(r["aborted"]) + len(r["assertion_logs"]), r["aborted"] + r["assertion_logs"],
            r["team_went_on"], r["exit"], r["wall_s"], "" if r["ok"] else "  <- see " + r["dir"]), flush=True)
    kills = sum(r["kills"] for r in rows)
    aborts = sum(len(r["aborted"]) for r in rows)
    aborting_runs = sum(1 for r in rows if r["aborted"] or r["assertion_logs"])
    failed = sum(1 for r in rows if not r["ok"])
    print("%d SIGKILLs in %d runs: %d survivors aborted (%d runs with an abort or assertion); %d runs failed; "
          "the team went on in %d of %d runs" % (kills, len(rows), aborts, aborting_runs, failed,
                                                 sum(1 for r in rows if r["team_went_on"]), len(rows)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"kills": kills, "runs": len(rows), "aborts": aborts, "failed_runs": failed, "rows": rows}, f,
                      indent=1)
    sys.exit(0 if aborts == 0 and failed == 0 else 1)


if __name__ == "__main__":
    main()
