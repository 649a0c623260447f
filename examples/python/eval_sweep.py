#!/usr/bin/python3
"""An evaluation sweep from Python: success rate against a parameter, plotted with matplotlib
when it is installed (a table and a CSV otherwise).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/eval_sweep.py \\
        --model run/model.safetensors --fov 50,70,90,110 --episodes 50 --figure fov.png
    ... --controller expert --tilt 0,10,20 --gripper virtual       # a baseline, another sweep

Each point is one seegrasp.evaluate() call (the `seegrasp eval` command in this process), so
the episodes are the CLI's: the same seed gives the same starts at every point.
"""

import argparse
import csv

import seegrasp


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", help="model file (for --controller policy)")
    p.add_argument("--controller", default="policy")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--gripper", default="physical")
    p.add_argument("--threads", type=int, default=0)
    sweep = p.add_mutually_exclusive_group(required=True)
    sweep.add_argument("--fov", help="camera FOVs, deg, comma-separated")
    sweep.add_argument("--tilt", help="table tilts, deg, comma-separated")
    p.add_argument("--figure", default="sweep.png", help="the figure (and FIGURE.csv beside it)")
    return p.parse_args()


def main():
    a = parse_args()
    parameter = "fov" if a.fov else "tilt"
    values = [float(v) for v in (a.fov or a.tilt).split(",")]
    rows = []
    for value in values:
        report = seegrasp.evaluate(model=a.model, controller=a.controller, episodes=a.episodes,
                                   gripper=a.gripper, threads=a.threads, **{parameter: value},
                                   progress=lambda e: None)
        rows.append((value, report["success_rate"], report["final_error_mm_median"]))
        print(f"{parameter} {value:6.1f}: success {100 * report['success_rate']:5.1f}%  "
              f"final error {report['final_error_mm_median']} mm")
    csv_path = a.figure.rsplit(".", 1)[0] + ".csv"
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        csv.writer(f).writerows([(parameter, "success_rate", "final_error_mm_median"), *rows])
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"eval_sweep: {csv_path} (matplotlib is not installed: no figure)")
        return
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot([r[0] for r in rows], [100 * r[1] for r in rows], "o-")
    ax.set_xlabel(f"{parameter} (deg)")
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.set_title(f"{a.controller}, {a.episodes} episodes per point")
    fig.tight_layout()
    fig.savefig(a.figure, dpi=120)
    print(f"eval_sweep: {a.figure} and {csv_path}")


if __name__ == "__main__":
    main()
