#!/usr/bin/python3
"""The peer benchmark: the same Siamese AlexNet in LibTorch (Debian's python3-torch), timed the way
`seegrasp bench` times ours, in the same run, with the our/peer ratios.

  /usr/bin/python3 tools/bench_peer.py [--seegrasp build/seegrasp] [--threads 2] [--quick]
                                       [--ours-json F] [--json OUT]

Peer figures (torch.set_num_threads(threads), random weights, random images):
  pair_ms_median      both branches + head, batch 1, torch.inference_mode()
  tick_ms_median/p99  LibTorch's best tick: one branch + head, with the target's features and its
                      half of the first layer (W_tgt f_tgt + b) cached, as ours does
  train_pairs_per_s   one Adam step on a batch of 256 pairs (MSE loss, both branches, as a
                      PyTorch training loop runs a Siamese pair), at 224 and at 128
Ours comes from `seegrasp bench --json` (run here unless --ours-json is given). Ratios are
ours / peer for speeds and peer / ours for latencies, so > 1 means we are faster.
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
            x = torch.relu(F.linear(net.branch(cur), w_cur) + cached)
            for i, layer in enumerate(net.head[1:], start=1):
                x = layer(x)
                if i + 1 < len(net.head):
                    x = torch.relu(x)
            return x

        ticks_ms, tick_cpu = timed(tick, ticks, warmup=5)
    return {"pair_ms_median": statistics.median(pair),
            "tick_ms_median": statistics.median(ticks_ms),
            "tick_ms_p99": percentile(ticks_ms, 0.99),
            "tick_cpu_ms": tick_cpu}


def bench_training(side, steps, batch=256):
    net = Siamese(3, 1.0, PAPER_HEAD).train()
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-4)
    cur = images(batch, side)
    tgt = images(1, side).expand(batch, -1, -1, -1)
    labels = torch.rand(batch, 4)
    loss_fn = torch.nn.MSELoss()

    def step():
        optimiser.zero_grad()
        loss = loss_fn(net(cur, tgt), labels)
        loss.backward()
        optimiser.step()

    ms, cpu = timed(step, steps, warmup=1)
    return {"train_step_ms_median": statistics.median(ms),
            "train_pairs_per_s": batch / (statistics.median(ms) / 1000.0),
            "train_cpu_ms_per_pair": cpu / batch}


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seegrasp", default=os.path.join(root, "build", "seegrasp"))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--ours-json", help="use this `seegrasp bench --json` report instead")
    parser.add_argument("--json", help="write the combined report here")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    if args.ours_json:
        with open(args.ours_json) as f:
            ours = json.load(f)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "ours.json")
            command = [args.seegrasp, "bench", "--threads", str(args.threads), "--json", out]
            if args.quick:
                command.append("--quick")
            print("running", " ".join(command), file=sys.stderr)
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            with open(out) as f:
                ours = json.load(f)

    ticks, pairs, steps = (50, 10, 1) if args.quick else (200, 30, 2)
    print(f"peer: LibTorch {torch.__version__}, {torch.get_num_threads()} threads", file=sys.stderr)
    peer = {"paper": bench_inference(224, ticks, pairs)}
    print("peer inference 224:", peer["paper"], file=sys.stderr)
    peer["paper"].update(bench_training(224, steps))
    print("peer training 224:", peer["paper"], file=sys.stderr)
    peer["paper_128"] = bench_training(128, steps)
    print("peer training 128:", peer["paper_128"], file=sys.stderr)

    o = ours["presets"]
    ratios = {
        "tick_speedup_vs_best_peer_tick": peer["paper"]["tick_ms_median"] / o["paper"]["tick_ms_median"],
        "tick_bf16_speedup_vs_best_peer_tick":
            peer["paper"]["tick_ms_median"] / o["paper"]["tick_bf16_ms_median"],
        "pair_speedup": peer["paper"]["pair_ms_median"] / o["paper"]["pair_ms_median"],
        "train_speedup_224": o["paper"]["train_pairs_per_s"] / peer["paper"]["train_pairs_per_s"],
        "train_speedup_128":
            o["paper_128"]["train_pairs_per_s"] / peer["paper_128"]["train_pairs_per_s"],
    }
    report = {"threads": args.threads, "torch_version": torch.__version__, "ours": ours,
              "peer": peer, "ratios": ratios}
    rows = [("tick 224, median (ms)", o["paper"]["tick_ms_median"], peer["paper"]["tick_ms_median"]),
            ("tick 224, p99 (ms)", o["paper"]["tick_ms_p99"], peer["paper"]["tick_ms_p99"]),
            ("tick 224 bf16 head, median (ms)", o["paper"]["tick_bf16_ms_median"],
             peer["paper"]["tick_ms_median"]),
            ("pair forward 224 (ms)", o["paper"]["pair_ms_median"], peer["paper"]["pair_ms_median"]),
            ("training 224 (pairs/s)", o["paper"]["train_pairs_per_s"],
             peer["paper"]["train_pairs_per_s"]),
            ("training 128 (pairs/s)", o["paper_128"]["train_pairs_per_s"],
             peer["paper_128"]["train_pairs_per_s"])]
    print(f"\n{'':34}{'seegrasp':>12}{'LibTorch':>12}{'ratio':>9}")
    for name, a, b in rows:
        ratio = a / b if "pairs/s" in name else b / a
        print(f"{name:34}{a:12.2f}{b:12.2f}{ratio:8.2f}x")
    print(f"(ratio > 1: seegrasp faster; {args.threads} threads; load average at our start "
          f"{ours.get('load_average_1min_at_start')})")
    # Process CPU time per unit of work: steadier than wall time on a shared machine (with
    # --threads 1 it is the work itself; with more threads both sides also count spinning).
    cpu_rows = [("tick 224, CPU ms", o["paper"].get("tick_cpu_ms"), peer["paper"]["tick_cpu_ms"]),
                ("training 224, CPU ms per pair", o["paper"].get("train_cpu_ms_per_pair"),
                 peer["paper"]["train_cpu_ms_per_pair"]),
                ("training 128, CPU ms per pair", o["paper_128"].get("train_cpu_ms_per_pair"),
                 peer["paper_128"]["train_cpu_ms_per_pair"])]
    for name, a, b in cpu_rows:
        if a:
            print(f"{name:34}{a:12.2f}{b:12.2f}{b / a:8.2f}x")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
