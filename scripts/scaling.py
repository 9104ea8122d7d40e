#!/usr/bin/env python3
"""Scaling of the simulator with the team, the obstacles and the threads (docs/results/scaling.md).

Each configuration is forest_400 with its workspace grown (or shrunk) in x and y so that the
robots keep forest_400's density (8 robots in 30 m x 30 m), or to a fixed side (--side), its
pillars and moving obstacles scaled with the area from the given obstacle count at 900 m^2. Every configuration runs at each
thread count, the thread counts alternating within a repetition so that both see the same load.
The table gives medians over the repetitions.

  scripts/scaling.py --mrnav build/bin/mrnav --out runs/scaling --robots 8,16,32 --obstacles 400 \
      --threads 1,2 --repeat 3 --duration 60 [--phase-slots 0] [--latency-ms 0,20] [--side 60]
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys

import yaml


def side_m(robots, side):
    """The world's side: the given one, or the one that keeps forest_400's density."""
    return side if side else 30.0 * math.sqrt(robots / 8.0)


def scenario(base, robots, obstacles, slots, latency_ms, duration, side=None):
    with open(base) as f:
        d = yaml.safe_load(f)
    scale = side_m(robots, side) / 30.0
    half = 15.0 * scale
    d["name"] = f"scaling_r{robots}_o{obstacles}_s{slots}_l{latency_ms}" + (f"_w{side:g}" if side else "")
    d["robots"] = robots
    d["duration_s"] = duration
    w = d["world"]
    w["workspace_min"] = [-half, -half, 0]
    w["workspace_max"] = [half, half, 6]
    w["dynamic"]["count"] = int(round(obstacles * scale * scale))
    w.setdefault("forest", {})["num_pillars"] = int(round(w.get("forest", {}).get("num_pillars", 70) * scale * scale))
    d.setdefault("timing", {})["mh_phase_slots"] = slots
    d["timing"]["mh_latency_s"] = latency_ms / 1000.0
    return d


def run(mrnav, path, threads, out):
    """Runs one configuration, or reads its summary when an earlier invocation ran it."""
    done = os.path.join(out, "summary.json")
    if os.path.exists(done):
        with open(done) as f:
            return json.load(f)
    subprocess.run([mrnav, "run", path, "--threads", str(threads), "--out", out, "--quiet", "--no-log",
                    "--max-slowdown", "1000"], check=True)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def row(cfg, threads, runs, side):
    med = lambda key: statistics.median(key(s) for s in runs)
    sim = runs[0]["sim_time_s"]
    return {
        "robots": cfg[0], "obstacles": cfg[1], "slots": cfg[2], "latency_ms": cfg[3], "threads": threads, "n": len(runs),
        "side_m": side_m(cfg[0], side),
        "cpu_per_sim_s": med(lambda s: s["cpu_time_s"] / sim),
        "wall_s": med(lambda s: s["wall_time_s"]),
        "rtf": med(lambda s: s["real_time_factor"]),
        "rss_mb": med(lambda s: s["peak_rss_mb"]),
        "mh_p50_ms": med(lambda s: s["timing"]["mh_plan_ms"]["p50"]),
        "mh_p99_ms": med(lambda s: s["timing"]["mh_plan_ms"]["p99"]),
        "hash": runs[0]["log_hash"], "same_log": len({s["log_hash"] for s in runs}) == 1,
        "episodes": runs[0]["collisions"]["episodes"], "deadlocked": runs[0]["robots_deadlocked"],
        "completed": runs[0]["tasks_completed"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mrnav", default="build/bin/mrnav")
    ap.add_argument("--base", default="scenarios/forest_400.yaml")
    ap.add_argument("--out", required=True)
    ap.add_argument("--robots", default="8,16,32,64")
    ap.add_argument("--obstacles", default="400")
    ap.add_argument("--phase-slots", default="0")
    ap.add_argument("--latency-ms", default="0", help="MH planning times (timing.mh_latency_s) [ms]")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--side", type=float, default=None, help="world side [m] (default: forest_400's density)")
    a = ap.parse_args()
    ints = lambda s: [int(x) for x in s.split(",")]
    os.makedirs(a.out, exist_ok=True)
    configs = [(r, o, k, l) for r in ints(a.robots) for o in ints(a.obstacles) for k in ints(a.phase_slots)
               for l in ints(a.latency_ms)]
    world = f"_w{a.side:g}" if a.side else ""
    results = {}
    for cfg in configs:
        name = f"r{cfg[0]}_o{cfg[1]}_s{cfg[2]}_l{cfg[3]}{world}"
        path = os.path.join(a.out, f"{name}.yaml")
        with open(path, "w") as f:
            yaml.safe_dump(scenario(a.base, *cfg, a.duration, a.side), f)
        for rep in range(a.repeat):
            order = ints(a.threads) if rep % 2 == 0 else list(reversed(ints(a.threads)))
            for t in order:
                out = os.path.join(a.out, f"{name}_t{t}_{rep}")
                s = run(a.mrnav, path, t, out)
                results.setdefault((cfg, t), []).append(s)
                print(f"robots {cfg[0]} obstacles {cfg[1]} slots {cfg[2]} latency {cfg[3]} ms threads {t} rep {rep}: "
                      f"{s['wall_time_s']:.1f} s wall, {s['cpu_time_s']:.1f} s CPU", file=sys.stderr, flush=True)
    rows = [row(cfg, t, runs, a.side) for (cfg, t), runs in results.items()]
    with open(os.path.join(a.out, "scaling.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print("| robots | side [m] | obstacles/900 m² | phase slots | planning time [ms] | threads | CPU s per sim s | wall [s] | × real time "
          "| speed-up | peak RSS [MB] | MH p50 / p99 [ms] | completed | episodes | deadlocked | log same for all threads |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        one = next(x for x in rows if (x["robots"], x["obstacles"], x["slots"], x["latency_ms"], x["threads"]) ==
                   (r["robots"], r["obstacles"], r["slots"], r["latency_ms"], 1))
        same = all(x["hash"] == r["hash"] for x in rows
                   if (x["robots"], x["obstacles"], x["slots"], x["latency_ms"]) ==
                   (r["robots"], r["obstacles"], r["slots"], r["latency_ms"]))
        print(f"| {r['robots']} | {r['side_m']:.1f} | {r['obstacles']} | {r['slots']} | {r['latency_ms']} | {r['threads']} | "
              f"{r['cpu_per_sim_s']:.3f} | {r['wall_s']:.1f} | {r['rtf']:.2f} | {one['wall_s'] / r['wall_s']:.2f} | "
              f"{r['rss_mb']:.0f} | {r['mh_p50_ms']:.2f} / {r['mh_p99_ms']:.1f} | {r['completed']} | "
              f"{r['episodes']} | {r['deadlocked']} | {'yes' if same and r['same_log'] else 'NO'} |")


if __name__ == "__main__":
    main()
