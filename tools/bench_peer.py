#!/usr/bin/python3
"""The peer benchmark: the same Siamese AlexNet in LibTorch (Debian's python3-torch on OpenBLAS),
doing the same work as ours, timed the way `seegrasp bench` times ours, in the same run, with the
our/peer ratios.

  /usr/bin/python3 tools/bench_peer.py [--seegrasp build/seegrasp] [--native build-native/seegrasp]
                                       [--threads 2] [--quick] [--ours-json F] [--json OUT]

Peer figures (torch.set_num_threads(threads), random weights, random images):
  pair_ms_median      both branches + head, batch 1, torch.inference_mode()
  tick_ms_median/p99  LibTorch's best tick: one branch + head, with the target's features and its
                      half of the first layer (W_tgt f_tgt + b) cached, as ours does
  train_pairs_per_s   one Adam step on a batch of 256 pairs sharing one target image (MSE loss),
                      the target branch run once per batch and its features expanded to the
                      batch, as ours does; at 224 and at 128
Ours comes from `seegrasp bench --json` (run here unless --ours-json is given). With --native, a
second build (configured with -DSEEGRASP_NATIVE=ON) runs the same benchmark in the same run and
its figures are compared with the portable build's. Ratios are ours / peer for speeds and
peer / ours for latencies, so > 1 means we are faster.

LibTorch must run on OpenBLAS: without libopenblas0-pthread, Debian's torch falls back to the
reference BLAS, 3-4x slower, which is no fair peer. The script refuses to run then unless
--allow-reference-blas is given (and then says so in the report).
Run on an idle machine: both sides share the same cores.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_nn_golden import Siamese  # noqa: E402  (the same torch network as the golden files)

PAPER_HEAD = [4096, 4096, 1024, 256, 64]


def blas_library():
    """The BLAS library torch's matrix products run on, from this process's mappings."""
    a = torch.randn(64, 64)
    (a @ a).sum().item()
    with open("/proc/self/maps") as maps:
        libraries = {line.split()[-1] for line in maps if ".so" in line}
    for lib in sorted(libraries):
        if "openblas" in os.path.basename(lib):
            return "openblas", lib
    for lib in sorted(libraries):
        name = os.path.basename(lib)
        if name.startswith("libblas") or name.startswith("libmkl"):
            return ("mkl" if "mkl" in name else "reference"), lib
    return "unknown", ""


def percentile(values, q):
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(len(v) - 1, lo + 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def timed(fn, repeats, warmup=2):
    """Wall ms of each repeat, and the process CPU ms per repeat (all threads)."""
    for _ in range(warmup):
        fn()
    out = []
    cpu0 = time.process_time()
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append((time.perf_counter() - start) * 1000.0)
    return out, (time.process_time() - cpu0) * 1000.0 / repeats


def images(n, side, channels=3):
    return torch.randint(0, 256, (n, channels, side, side), dtype=torch.uint8).float() / 255.0


def head(net, x, first=0):
    for i, layer in enumerate(net.head[first:], start=first):
        x = layer(x)
        if i + 1 < len(net.head):
            x = torch.relu(x)
    return x


def bench_inference(side, ticks, pairs):
    net = Siamese(3, 1.0, PAPER_HEAD).eval()
    cur, tgt = images(1, side), images(1, side)
    with torch.inference_mode():
        pair, _ = timed(lambda: net(cur, tgt), pairs)
        # Cached target: its features and its half of the first layer, computed once.
        f = net.branch(tgt).shape[1]
        w0, b0 = net.head[0].weight, net.head[0].bias
        w_cur = w0[:, :f].contiguous()
        cached = F.linear(net.branch(tgt), w0[:, f:], b0)

        def tick():
            return head(net, torch.relu(F.linear(net.branch(cur), w_cur) + cached), first=1)

        ticks_ms, tick_cpu = timed(tick, ticks, warmup=5)
    return {"pair_ms_median": statistics.median(pair),
            "tick_ms_median": statistics.median(ticks_ms),
            "tick_ms_p99": percentile(ticks_ms, 0.99),
            "tick_cpu_ms": tick_cpu}


def bench_training(side, steps, batch=256):
    net = Siamese(3, 1.0, PAPER_HEAD).train()
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-4)
    cur = images(batch, side)
    tgt = images(1, side)
    labels = torch.rand(batch, 4)
    loss_fn = torch.nn.MSELoss()

    def step():
        # One target branch per batch, its features expanded to every pair: autograd sums the
        # pairs' gradients into it, the exact gradient of the batch with the target repeated.
        optimiser.zero_grad()
        f_tgt = net.branch(tgt).expand(batch, -1)
        x = torch.cat([net.branch(cur), f_tgt], dim=1)
        loss = loss_fn(head(net, x), labels)
        loss.backward()
        optimiser.step()

    ms, cpu = timed(step, steps, warmup=1)
    return {"train_step_ms_median": statistics.median(ms),
            "train_pairs_per_s": batch / (statistics.median(ms) / 1000.0),
            "train_cpu_ms_per_pair": cpu / batch}


def run_ours(binary, threads, quick, what):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "ours.json")
        command = [binary, "bench", "--sections", "presets", "--threads", str(threads),
                   "--json", out]
        if quick:
            command.append("--quick")
        print(f"running ({what})", " ".join(command), file=sys.stderr)
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)


def load_average():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seegrasp", default=os.path.join(root, "build", "seegrasp"))
    parser.add_argument("--native", help="a -DSEEGRASP_NATIVE=ON build's seegrasp, compared with "
                        "--seegrasp in the same run")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--ours-json", help="use this `seegrasp bench --json` report instead")
    parser.add_argument("--json", help="write the combined report here")
    parser.add_argument("--allow-reference-blas", action="store_true",
                        help="run even when torch is not on OpenBLAS (the report says so)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    blas, blas_path = blas_library()
    print(f"peer: LibTorch {torch.__version__}, {torch.get_num_threads()} threads, BLAS {blas} "
          f"({blas_path})", file=sys.stderr)
    if blas != "openblas":
        message = (f"LibTorch runs on the {blas} BLAS ({blas_path or 'not found'}), not OpenBLAS: "
                   "3-4x slower than its best, no fair peer. Install libopenblas0-pthread "
                   "(tools/install_deps.sh full).")
        if not args.allow_reference_blas:
            sys.exit("bench_peer.py: " + message + " Refusing (--allow-reference-blas overrides).")
        print("WARNING: " + message + " The ratios below flatter us.", file=sys.stderr)

    load_start = load_average()
    if args.ours_json:
        with open(args.ours_json) as f:
            ours = json.load(f)
    else:
        ours = run_ours(args.seegrasp, args.threads, args.quick, "portable build")
    native = run_ours(args.native, args.threads, args.quick, "native build") if args.native else None

    ticks, pairs, steps = (50, 10, 1) if args.quick else (200, 30, 2)
    peer = {"paper": bench_inference(224, ticks, pairs)}
    print("peer inference 224:", peer["paper"], file=sys.stderr)
    peer["paper"].update(bench_training(224, steps))
    print("peer training 224:", peer["paper"], file=sys.stderr)
    peer["paper_128"] = bench_training(128, steps)
    print("peer training 128:", peer["paper_128"], file=sys.stderr)
    load_end = load_average()

    o = ours["presets"]
    p = peer["paper"]
    rows = [("tick 224 f32, median (ms)", o["paper"]["tick_ms_median"], p["tick_ms_median"]),
            ("tick 224 f32, p99 (ms)", o["paper"]["tick_ms_p99"], p["tick_ms_p99"]),
            ("tick 224 bf16 head, median (ms)", o["paper"]["tick_bf16_ms_median"],
             p["tick_ms_median"]),
            ("tick 224 int8 head, median (ms)", o["paper"].get("tick_int8_ms_median"),
             p["tick_ms_median"]),
            ("pair forward 224 (ms)", o["paper"]["pair_ms_median"], p["pair_ms_median"]),
            ("training 224 (pairs/s)", o["paper"]["train_pairs_per_s"], p["train_pairs_per_s"]),
            ("training 128 (pairs/s)", o["paper_128"]["train_pairs_per_s"],
             peer["paper_128"]["train_pairs_per_s"])]
    ratios = {}
    print(f"\n{'':36}{'seegrasp':>12}{'LibTorch':>12}{'ratio':>9}")
    for name, a, b in rows:
        if a is None:
            continue
        ratio = a / b if "pairs/s" in name else b / a
        ratios[name] = ratio
        print(f"{name:36}{a:12.2f}{b:12.2f}{ratio:8.2f}x")
    only_ours = [("tick 224, one thread, f32 median / p99 (ms)", "tick_1thread_f32"),
                 ("tick 224, one thread, int8 median / p99 (ms)", "tick_1thread_int8")]
    for name, key in only_ours:
        if key + "_ms_median" in o["paper"]:
            print(f"{name:46}{o['paper'][key + '_ms_median']:8.2f} / "
                  f"{o['paper'][key + '_ms_p99']:.2f}")
    if "quick" in o:
        print(f"{'quick preset tick, median (ms)':46}{o['quick']['tick_ms_median']:8.3f}")
    print(f"(ratio > 1: seegrasp faster; {args.threads} threads; kernels "
          f"{o['paper'].get('kernels')}; 1-minute load average {load_start:.2f} at the start, "
          f"{load_end:.2f} at the end)")
    # Process CPU time per unit of work: steadier than wall time on a shared machine (with
    # --threads 1 it is the work itself; with more threads both sides also count spinning).
    cpu_rows = [("tick 224, CPU ms", o["paper"].get("tick_cpu_ms"), p["tick_cpu_ms"]),
                ("training 224, CPU ms per pair", o["paper"].get("train_cpu_ms_per_pair"),
                 p["train_cpu_ms_per_pair"]),
                ("training 128, CPU ms per pair", o["paper_128"].get("train_cpu_ms_per_pair"),
                 peer["paper_128"]["train_cpu_ms_per_pair"])]
    for name, a, b in cpu_rows:
        if a:
            print(f"{name:36}{a:12.2f}{b:12.2f}{b / a:8.2f}x")
    comparison = {}
    if native:
        print(f"\n{'portable vs native build':36}{'portable':>12}{'native':>12}{'ratio':>9}")
        keys = ["tick_ms_median", "tick_ms_p99", "tick_bf16_ms_median", "tick_int8_ms_median",
                "tick_1thread_f32_ms_p99", "tick_1thread_int8_ms_p99", "pair_ms_median",
                "train_pairs_per_s"]
        for preset in ("paper", "paper_128", "quick"):
            for key in keys:
                a = o.get(preset, {}).get(key)
                b = native["presets"].get(preset, {}).get(key)
                if a is None or b is None:
                    continue
                # > 1: the portable build is faster.
                ratio = a / b if key == "train_pairs_per_s" else b / a
                comparison[f"{preset} {key}"] = ratio
                print(f"{preset + ' ' + key:36}{a:12.2f}{b:12.2f}{ratio:8.2f}x")
    report = {"threads": args.threads, "torch_version": torch.__version__, "blas": blas,
              "blas_library": blas_path, "load_average_1min": [load_start, load_end],
              "ours": ours, "native": native, "peer": peer, "ratios": ratios,
              "portable_vs_native": comparison}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
