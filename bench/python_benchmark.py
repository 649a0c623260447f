#!/usr/bin/python3
"""What the Python package adds to the C++ library (docs/python.md, "Cost"), measured on this
machine in one run:

  tick      a Python tick loop (Observation.from_circle, Controller.tick, the velocity read)
            against the same loop in C++ (seegrasp._seegrasp._tick_loop) on the same controller,
            for random-weight quick and paper models; rounds interleaved, medians reported
  evaluate  seegrasp.evaluate() against `build/seegrasp eval` on the same episodes

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/python_benchmark.py [--cli build/seegrasp]
       [--episodes 20] [--rounds 7] [--sections tick,evaluate]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import seegrasp
from seegrasp import _seegrasp

# (preset, ticks per round): about a second of ticking per round on the development machine.
PRESETS = (("quick", 2000), ("paper", 20))


def controller_for(preset, folder):
    model = seegrasp.Model.random(preset, seed=1)
    model.label_normalization = {"action_min": [-0.3, -0.3, -0.3, 0.0],
                                 "action_max": [0.3, 0.3, 0.3, 1.0]}
    model.setup = {"gripper_max_width": 0.08}
    path = os.path.join(folder, preset + ".safetensors")
    model.save(path)
    # stop_speed 0: the controller never latches Converged, every tick runs the network.
    return seegrasp.Controller.load(path, seegrasp.ControllerConfig(stop_speed=0.0))


def python_loop(controller, side, count, radius_fraction=0.2):
    centre, size, dt = (side * 0.5, side * 0.45), (side, side), 0.04
    radius = side * radius_fraction
    from_circle, tick = seegrasp.Observation.from_circle, controller.tick
    start = time.perf_counter()
    for _ in range(count):
        command = tick(from_circle(centre, radius, size), dt)
        command.camera_linear_velocity
    return time.perf_counter() - start


def cpp_loop(controller, side, count, radius_fraction=0.2):
    return _seegrasp._tick_loop(controller, (side * 0.5, side * 0.45), side * radius_fraction,
                                (side, side), 0.04, count)


def interleaved(controller, side, count, rounds, radius_fraction):
    """Median C++ and Python s/tick over rounds, and the median per-round difference."""
    cpp, py = [], []
    for k in range(rounds):
        # Which loop runs first alternates, so that a drift of the load does not favour one.
        if k % 2:
            py.append(python_loop(controller, side, count, radius_fraction) / count)
        cpp.append(cpp_loop(controller, side, count, radius_fraction) / count)
        if not k % 2:
            py.append(python_loop(controller, side, count, radius_fraction) / count)
    return (statistics.median(cpp), statistics.median(py),
            statistics.median(b - a for a, b in zip(cpp, py)))


def tick_section(rounds):
    print("tick: Python loop vs the same loop in C++, same controller, "
          f"{rounds} interleaved rounds (medians; the difference is the median of the rounds')")
    print(f"  {'preset':8} {'C++ us/tick':>12} {'Python us/tick':>15} {'overhead':>9}")
    with tempfile.TemporaryDirectory() as folder:
        binding = None
        for preset, count in PRESETS:
            controller = controller_for(preset, folder)
            side = controller.iconic_shape[0]
            python_loop(controller, side, max(1, count // 10))  # warm-up
            c, p, diff = interleaved(controller, side, count, rounds, 0.2)
            print(f"  {preset:8} {c * 1e6:12.1f} {p * 1e6:15.1f} {100 * diff / c:8.2f}%"
                  f"   ({1e6 * diff:+.2f} us/tick)")
            if binding is None:
                # The binding alone: a radius-0 circle is "too small", NoTarget, no network.
                bc, bp, binding = interleaved(controller, side, 20000, rounds, 0.0)
                print(f"  binding: {bc * 1e6:.2f} us/tick in C++ without the network, "
                      f"{bp * 1e6:.2f} us in Python: {binding * 1e6:+.2f} us per tick")
            print(f"    the binding's {binding * 1e6:.2f} us are {100 * binding / c:.2f}% of "
                  f"this preset's C++ tick")


def evaluate_section(cli, episodes):
    print(f"evaluate: seegrasp.evaluate() vs `seegrasp eval` on the same {episodes} episodes, "
          "2 threads (the CLI's time includes its process start)")
    with tempfile.TemporaryDirectory() as folder:
        model = seegrasp.Model.random("quick", seed=1)
        model.label_normalization = {"action_min": [-0.3, -0.3, -0.3, 0.0],
                                     "action_max": [0.3, 0.3, 0.3, 1.0]}
        model.setup = {"gripper_max_width": 0.08}
        model.save(os.path.join(folder, "m.safetensors"))
        for controller, extra in (("expert", {}),
                                  ("policy", {"model": os.path.join(folder, "m.safetensors")})):
            options = dict(controller=controller, episodes=episodes, threads=2, **extra)
            argv = seegrasp.command_line("evaluate", options)
            start = time.perf_counter()
            subprocess.run([cli, *argv, "--json", os.path.join(folder, "cli.json")], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            cli_s = time.perf_counter() - start
            start = time.perf_counter()
            seegrasp.evaluate(progress=lambda e: None, **options)
            py_s = time.perf_counter() - start
            print(f"  {controller:7} CLI {cli_s:6.2f} s   Python {py_s:6.2f} s   "
                  f"({100 * (py_s - cli_s) / cli_s:+.1f}%)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cli", default="build/seegrasp")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--sections", default="tick,evaluate")
    a = parser.parse_args()
    print(f"seegrasp {seegrasp.__version__}, Python {sys.version.split()[0]}, "
          f"load {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    sections = a.sections.split(",")
    if "tick" in sections:
        tick_section(a.rounds)
    if "evaluate" in sections:
        evaluate_section(a.cli, a.episodes)


if __name__ == "__main__":
    main()
