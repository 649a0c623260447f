#!/usr/bin/env python3
"""Tune the IBVS and sequential baselines as a practitioner would, on development seeds.

For each scenario, every point of a small grid is evaluated with `seegrasp eval` on the
development seed (never the seeds the reports use: the demo reports seed 1000), and the setting
with the most lifted episodes is chosen (ties: fewer knocked, then fewer neighbours disturbed,
then the shorter median time to lift). Writes DIR/sweep.json (every point's figures), DIR/tuned.md
(the table, the chosen settings) and prints the `seegrasp eval` flags of each choice.

    tools/tune_baselines.py --out runs/tune                       # the documented sweep
    tools/tune_baselines.py --out runs/tune --scenarios static --episodes 20 -- --camera rgb

Grids (docs/evaluation.md, "Tuned baselines"):
  IBVS        --ibvs-gain L0,LINF in {5,1 10,2 20,4} x --ibvs-close-tolerance in
              {0.02 0.04 0.06 0.08 0.12}
  sequential  closing at convergence, or --sequential-close-error in {0.02 0.04 0.06 0.1} x
              --sequential-steady-ticks in {1 3}
Arguments after `--` go to every `seegrasp eval` (e.g. --camera rgb, --latency 0).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

IBVS_GAINS = ["5,1", "10,2", "20,4"]
IBVS_TOLERANCES = [0.02, 0.04, 0.06, 0.08, 0.12]
SEQUENTIAL_ERRORS = [0.02, 0.04, 0.06, 0.1]
SEQUENTIAL_STEADY = [1, 3]


def scenario_args(spec):
    """`static`, `clutter`, `dynamic:M/S` -> seegrasp eval's options."""
    if spec.startswith("dynamic:"):
        return ["--scenario", "dynamic", "--target-speed", spec.split(":", 1)[1]]
    if spec in ("static", "clutter"):
        return ["--scenario", spec]
    raise SystemExit(f"tune_baselines: --scenarios item '{spec}': expected static, clutter or "
                     "dynamic:<m/s>")


def grid():
    """(controller, label, flags) for every point, the untuned defaults first."""
    points = [("ibvs", "gain 10,2, tolerance 0.02 (default)", [])]
    for gain in IBVS_GAINS:
        for tol in IBVS_TOLERANCES:
            if gain == "10,2" and tol == 0.02:
                continue
            points.append(("ibvs", f"gain {gain}, tolerance {tol:g}",
                           ["--ibvs-gain", gain, "--ibvs-close-tolerance", f"{tol:g}"]))
    points.append(("sequential", "closes at convergence (default)", []))
    for err in SEQUENTIAL_ERRORS:
        for steady in SEQUENTIAL_STEADY:
            points.append(("sequential", f"closes below {err:g} for {steady} frames",
                           ["--sequential-close-error", f"{err:g}",
                            "--sequential-steady-ticks", str(steady)]))
    return points


def evaluate(seegrasp, controller, flags, scenario, episodes, seed, extra):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "eval.json")
        cmd = [seegrasp, "eval", "--controller", controller, "--episodes", str(episodes),
               "--seed", str(seed), "--json", out] + scenario_args(scenario) + flags + extra
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            raise SystemExit(f"tune_baselines: {' '.join(cmd)} failed:\n{done.stderr}")
        with open(out) as f:
            return json.load(f)


def figure(report, key):
    value = report.get(key)
    return float("nan") if value is None else float(value)


def rank(point):
    """Sort key: most lifted, then fewest knocked, fewest disturbed neighbours, fastest lift."""
    def or_zero(x):
        return 0.0 if x != x else x
    def or_inf(x):
        return float("inf") if x != x else x
    return (-point["lifted"], or_zero(point["knocked"]), or_zero(point["disturbed"]),
            or_inf(point["time_to_lift_s"]))


def percent(x):
    return "–" if x != x else f"{100 * x:.1f}%"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seegrasp", default="build/seegrasp", help="the CLI (default %(default)s)")
    ap.add_argument("--scenarios", default="static,dynamic:0.03,dynamic:0.06,clutter",
                    help="comma-separated: static, clutter, dynamic:<m/s> (default %(default)s)")
    ap.add_argument("--episodes", type=int, default=40, help="per point (default %(default)s)")
    ap.add_argument("--seed", type=int, default=500,
                    help="development seed; never the reported ones (default %(default)s)")
    ap.add_argument("--out", required=True, help="folder for sweep.json and tuned.md")
    ap.add_argument("extra", nargs="*", help="after --: options for every seegrasp eval")
    a = ap.parse_args()
    if a.seed == 1000:
        raise SystemExit("tune_baselines: --seed 1000 is the demo's reporting seed: tune on "
                         "another (the default is 500)")
    os.makedirs(a.out, exist_ok=True)
    scenarios = [s for s in a.scenarios.split(",") if s]
    results = {}
    chosen = {}
    for scenario in scenarios:
        rows = []
        for controller, label, flags in grid():
            r = evaluate(a.seegrasp, controller, flags, scenario, a.episodes, a.seed, a.extra)
            agg = r["aggregate"] if "aggregate" in r else r
            point = {"controller": controller, "setting": label, "flags": flags,
                     "lifted": figure(agg, "success_rate"),
                     "knocked": figure(agg, "knocked_rate"),
                     "disturbed": figure(agg, "neighbour_disturbed_rate"),
                     "time_to_lift_s": figure(agg, "time_to_lift_s_median")}
            rows.append(point)
            print(f"{scenario:>14} {controller:>10} {label:<40} lifted {percent(point['lifted'])}"
                  f"  knocked {percent(point['knocked'])}", file=sys.stderr, flush=True)
        results[scenario] = rows
        chosen[scenario] = {c: min((p for p in rows if p["controller"] == c), key=rank)
                            for c in ("ibvs", "sequential")}
    def no_nan(point):
        return {k: (None if isinstance(v, float) and v != v else v) for k, v in point.items()}
    with open(os.path.join(a.out, "sweep.json"), "w") as f:
        json.dump({"format": "seegrasp-baseline-sweep", "seed": a.seed, "episodes": a.episodes,
                   "extra_args": a.extra,
                   "points": {s: [no_nan(p) for p in rows] for s, rows in results.items()},
                   "chosen": {s: {c: p["flags"] for c, p in v.items()}
                              for s, v in chosen.items()}}, f, indent=1, allow_nan=False,
                  default=str)
    lines = [f"Development seed {a.seed}, {a.episodes} episodes per point"
             + (f", `{' '.join(a.extra)}`" if a.extra else "") + ".", ""]
    for scenario in scenarios:
        lines += [f"### {scenario}", "", "| controller | setting | lifted | knocked | "
                  "neighbour disturbed | time to lift (s) | chosen |", "|---|---|---|---|---|---|---|"]
        for p in results[scenario]:
            mark = "**yes**" if p is chosen[scenario][p["controller"]] else ""
            t = p["time_to_lift_s"]
            lines.append(f"| {p['controller']} | {p['setting']} | {percent(p['lifted'])} | "
                         f"{percent(p['knocked'])} | {percent(p['disturbed'])} | "
                         f"{'–' if t != t else f'{t:.2f}'} | {mark} |")
        lines.append("")
    with open(os.path.join(a.out, "tuned.md"), "w") as f:
        f.write("\n".join(lines))
    for scenario in scenarios:
        for c, p in chosen[scenario].items():
            print(f"{scenario}: {c} {' '.join(p['flags']) or '(the defaults)'}")


if __name__ == "__main__":
    main()
