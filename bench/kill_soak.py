#!/usr/bin/env python3
"""Kill soak: SIGKILL random agents of 8-process teams, again and again, and count the survivors that abort.

Every run is `coopnav run` of random_8robots (8 agents, IMDCL, robot 8 not leaving, 60 s) at `--pace PACE`
under a fault plan of KILLS_PER_RUN (3) SIGKILLs of distinct random agents, the k-th once its victim completed
step 30 + k GAP (GAP = 100 steps: 5 s at pace 2, more than the 4 s in which the team drops a dead peer). So
every kill is survived by the agents still running (5 of 8 at the end: still the majority the team needs), and
each of them has to notice the death. Fast DDS
2.9.1 could abort a survivor when the dead peer's participant lease expired (RELIABILITY.md). A run counts
  aborts   processes that died of SIGABRT (the PDP.cpp:1140 assertion), SIGSEGV, SIGBUS, SIGILL or SIGFPE, or
           whose logs hold an assertion message
  failures runs where a process not killed did not exit 0 or did not complete every step (the team did not
           go on), or a kill did not fire
Plain python3. usage:
  kill_soak.py --bin BUILD/bin [--kills 200] [--per-run 3] [--pace 2] [--gap 100] [--seed 1] [--qos FILE:PROFILE]
               [--out DIR] [--json FILE]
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


def plan_text(rng, kills, first, gap):
    victims = rng.sample(ROBOTS, kills)
    lines = ["name: kill_soak", "description: %d SIGKILLs of random agents" % kills, "events:"]
    for k, victim in enumerate(victims):
        lines.append("  - {at_step: %d, action: kill, agent: %d}" % (first + k * gap, victim))
    return "\n".join(lines) + "\n", victims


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
    first, gap = 30, args.gap
    steps = first + kills * gap + 30
    duration = (steps + 9) // 10  # dt 0.1
    run_dir = os.path.join(out, "run%03d" % index)
    os.makedirs(run_dir, exist_ok=True)
    scen = os.path.join(run_dir, "scenario.yaml")
    plan = os.path.join(run_dir, "plan.yaml")
    with open(scen, "w") as f:
        f.write(scenario_text(duration))
    text, victims = plan_text(rng, kills, first, gap)
    with open(plan, "w") as f:
        f.write(text)
    cmd = [os.path.join(args.bin, "coopnav"), "run", scen, "--algorithms", "imdcl", "--no-plots", "--pace",
           str(args.pace), "--fault-plan", plan, "--out", os.path.join(run_dir, "run"), "--domain",
           str(1 + (os.getpid() * 7 + index) % 230), "--agent-log-level", "info",
           "--timeout", str(int(steps / 10 / args.pace + 120))]
    if args.qos:
        cmd += ["--qos", args.qos]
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
    # SIGABRT (a failed assertion), SIGSEGV, SIGBUS, SIGILL, SIGFPE: died by itself. SIGKILL/SIGINT/SIGTERM of a
    # process the plan did not kill come from `coopnav run --timeout` (the run is a failure, not an abort).
    aborted = sorted(n for n, q in procs.items()
                     if -q.get("exit_code", 0) in (4, 6, 7, 8, 11) and not q.get("killed_by_plan"))
    asserted = []
    for log in glob.glob(os.path.join(run, "**", "*.log"), recursive=True):
        with open(log, errors="replace") as f:
            text = f.read()
        if "Assertion" in text or "check_remote_participant_liveliness" in text:
            asserted.append(os.path.relpath(log, run))
    last = {r: state_steps(os.path.join(run, "agent_%d" % r, "state.csv")) for r in ROBOTS}
    went_on = all(last[r] >= duration * 10 for r in ROBOTS if r not in victims)
    ok = p.returncode == 0 and not aborted and not asserted and went_on and fired == kills
    return {"run": index, "kills": fired, "planned_kills": kills, "aborted": aborted, "assertion_logs": asserted,
            "exit": p.returncode, "last_steps": last, "steps": steps, "team_went_on": went_on, "ok": ok,
            "wall_s": round(wall, 1), "dir": run_dir}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True, help="the build's bin directory (coopnav, coopnav-agent)")
    ap.add_argument("--kills", type=int, default=200)
    ap.add_argument("--per-run", type=int, default=3,
                    help="kills per run (at most 3: the team is the majority of its 8, RELIABILITY.md)")
    ap.add_argument("--pace", type=float, default=2.0)
    ap.add_argument("--gap", type=int, default=100, help="steps from one kill to the next")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--qos", default=None, help="DDS profiles FILE:PROFILE for every process (default: the default profile)")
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
