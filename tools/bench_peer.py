#!/usr/bin/python3
"""The speed figures of docs/network.md in one run: seegrasp's network beside the same Siamese
AlexNet in LibTorch (Debian's python3-torch on OpenBLAS), doing the same work, timed the same
way, with the ratios, the goals and (with --native) a -march=native build of seegrasp.

  /usr/bin/python3 tools/bench_peer.py [--seegrasp build/seegrasp] [--native build-native/seegrasp]
                                       [--threads 2] [--presets paper,quick] [--quick]
                                       [--profile] [--json OUT] [--markdown OUT]

Ours: `seegrasp bench --sections presets --preset P --json F` for each preset in --presets, each
in its own process: the control tick (median, p99, process CPU time) with the float32, bf16 and
int8 heads on --threads threads and with the float32 and int8 heads on one thread, the full pair
forward, and a training step on 256 pairs (zero gradients + forward/backward + Adam).

The peer (torch.set_num_threads, random weights, random images), at its best:
  tick            one branch + head at batch 1 under torch.inference_mode(), the target's
                  features and its half of the first layer (W_tgt f_tgt + b) cached, as ours
                  does; on --threads threads and on one
  pair            both branches + head, batch 1
  training        one Adam step on 256 pairs sharing one target image (MSE loss), the target
                  branch run once per batch and its features expanded to the batch, as ours does
With --profile, a last `seegrasp bench --preset paper --profile` times every stage of our tick and
of our training step (per layer: input transform, products, output transform, barrier wait) and
the tables of it close the report.
Each peer figure is taken in every memory format of --peer-formats (NCHW "contiguous" and
"channels_last", which oneDNN may prefer) and the best one is kept (the report says which).

LibTorch must run on OpenBLAS: without libopenblas0-pthread, Debian's torch falls back to the
reference BLAS, 3-4x slower, which is no fair peer. The script refuses to run then unless
--allow-reference-blas is given (and then says so in the report). Run on an idle machine: both
sides share the same cores; the 1-minute load average is printed at the start and the end, and
the ratios (both sides in the same run) are the figures that survive load.
"""
import argparse
import ctypes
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


def set_blas_threads(path, n):
    """OpenBLAS's pthread build keeps its own thread pool, which torch.set_num_threads does not
    size: set it too, so that a one-thread peer really runs on one thread."""
    if not path or "openblas" not in os.path.basename(path):
        return
    try:
        ctypes.CDLL(path).openblas_set_num_threads(ctypes.c_int(n))
    except (OSError, AttributeError) as error:
        print(f"WARNING: cannot set OpenBLAS's thread count ({error})", file=sys.stderr)


def set_threads(n):
    torch.set_num_threads(n)
    set_blas_threads(BLAS_PATH, n)


BLAS_PATH = ""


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


def images(n, side, fmt, channels=3):
    x = torch.randint(0, 256, (n, channels, side, side), dtype=torch.uint8).float() / 255.0
    return x.contiguous(memory_format=fmt)


def head(net, x, first=0):
    for i, layer in enumerate(net.head[first:], start=first):
        x = layer(x)
        if i + 1 < len(net.head):
            x = torch.relu(x)
    return x


def memory_format(name):
    return {"contiguous": torch.contiguous_format, "channels_last": torch.channels_last}[name]


def bench_inference(side, threads, ticks, pairs, fmt_name):
    fmt = memory_format(fmt_name)
    net = Siamese(3, 1.0, PAPER_HEAD).eval().to(memory_format=fmt)
    cur, tgt = images(1, side, fmt), images(1, side, fmt)
    out = {"format": fmt_name}
    with torch.inference_mode():
        # Cached target: its features and its half of the first layer, computed once.
        f = net.branch(tgt).shape[1]
        w0, b0 = net.head[0].weight, net.head[0].bias
        w_cur = w0[:, :f].contiguous()
        cached = F.linear(net.branch(tgt), w0[:, f:], b0)

        def tick():
            return head(net, torch.relu(F.linear(net.branch(cur), w_cur) + cached), first=1)

        for n in sorted({threads, 1}, reverse=True):
            set_threads(n)
            ms, cpu = timed(tick, ticks, warmup=5)
            key = "tick" if n == threads else "tick_1thread"
            out[key + "_ms_median"] = statistics.median(ms)
            out[key + "_ms_p99"] = percentile(ms, 0.99)
            out[key + "_cpu_ms"] = cpu
        set_threads(threads)
        pair, _ = timed(lambda: net(cur, tgt), pairs)
        out["pair_ms_median"] = statistics.median(pair)
    return out


def bench_training(side, steps, fmt_name, batch=256):
    fmt = memory_format(fmt_name)
    net = Siamese(3, 1.0, PAPER_HEAD).train().to(memory_format=fmt)
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-4)
    cur = images(batch, side, fmt)
    tgt = images(1, side, fmt)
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
    return {"format": fmt_name, "train_step_ms_median": statistics.median(ms),
            "train_pairs_per_s": batch / (statistics.median(ms) / 1000.0),
            "train_cpu_ms_per_pair": cpu / batch}


def best_of(runs, key, higher_is_better=False):
    pick = max if higher_is_better else min
    return pick(runs, key=lambda r: r[key])


def run_ours(binary, threads, presets, quick, what):
    """`seegrasp bench --sections presets` for each preset, each in its own process."""
    report = {"presets": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for preset in presets:
            out = os.path.join(tmp, preset + ".json")
            command = [binary, "bench", "--sections", "presets", "--preset", preset,
                       "--threads", str(threads), "--json", out]
            if quick:
                command.append("--quick")
            print(f"running ({what})", " ".join(command), file=sys.stderr)
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            with open(out) as f:
                one = json.load(f)
            report["presets"][preset] = one["presets"][preset]
            report["kernels"] = one.get("kernels")
    return report


# Multiply-adds of the five convolutions at 224 px computed directly (out positions x out
# channels x in channels x kernel area): the work the issue counts GFLOP/s against.
CONV_MACS_224 = (55 * 55 * 64 * 3 * 121 + 27 * 27 * 192 * 64 * 25 + 13 * 13 * 384 * 192 * 9
                 + 13 * 13 * 256 * 384 * 9 + 13 * 13 * 256 * 256 * 9)


def profile_tables(binary, threads):
    """Our stage profile of the paper preset (tick and training step) as markdown."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "profile.json")
        command = [binary, "bench", "--sections", "presets", "--preset", "paper", "--threads",
                   str(threads), "--profile", "--quick", "--json", out]
        print("running (profile)", " ".join(command), file=sys.stderr)
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            profile = json.load(f)["presets"]["paper"]["profile"]
    lines = []
    for key, title in (("tick", "tick (batch 1), ms per tick"),
                       ("training", "training step (batch 256, the optimiser excluded), ms per step")):
        p = profile[key]
        total = p["call_wall_ms"]
        lines += ["", f"Profile of the paper preset's {title}, {p['threads']} threads, mean of "
                  f"{p['calls']} call(s): wall = mean over the threads, slowest = the slowest "
                  "thread, CPU = the threads' CPU time summed; a 'wait' is time at the barrier "
                  "after the stage.", "",
                  "| stage | wall | slowest | CPU | share |", "|---|---|---|---|---|"]
        for st in p["stages"]:
            lines.append(f"| {st['stage']} | {st['wall_ms']:.3f} | {st['wall_max_ms']:.3f} | "
                         f"{st['cpu_ms']:.3f} | {100 * st['wall_ms'] / total:.1f}% |")
        lines.append(f"| whole call | {total:.3f} | | | |")
        if key == "tick":
            branch = sum(st["wall_ms"] for st in p["stages"]
                         if not st["stage"].startswith("head"))
            lines += ["", f"Branch (everything before the head): {branch:.2f} ms, "
                      f"{2 * CONV_MACS_224 / branch / 1e6:.0f} GFLOP/s counted as direct "
                      f"convolution ({2 * CONV_MACS_224 / 1e9:.3f} GFLOP); head "
                      f"{total - branch:.2f} ms."]
    return profile, lines


def load_average():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def fmt(value, digits=2):
    return "–" if value is None else f"{value:.{digits}f}"


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seegrasp", default=os.path.join(root, "build", "seegrasp"))
    parser.add_argument("--native", help="a -DSEEGRASP_NATIVE=ON build's seegrasp, compared with "
                        "--seegrasp in the same run")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--presets", default="paper,quick",
                        help="our presets to run (comma-separated: paper, paper_128, quick); the "
                        "peer runs the paper network at 224 (and at 128 with paper_128)")
    parser.add_argument("--peer-formats", default="contiguous,channels_last",
                        help="LibTorch memory formats to try; the best of each figure is kept")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--ours-json", help="use this `seegrasp bench --json` report instead")
    parser.add_argument("--profile", action="store_true",
                        help="finally profile our paper preset's tick and training step per stage")
    parser.add_argument("--json", help="write the combined report here")
    parser.add_argument("--markdown", help="write the figures table (markdown) here")
    parser.add_argument("--allow-reference-blas", action="store_true",
                        help="run even when torch is not on OpenBLAS (the report says so)")
    args = parser.parse_args()
    presets = [p for p in args.presets.split(",") if p]
    for p in presets:
        if p not in ("paper", "paper_128", "quick"):
            parser.error(f"--presets: unknown preset {p!r} (paper, paper_128, quick)")
    formats = [f for f in args.peer_formats.split(",") if f]
    for f in formats:
        if f not in ("contiguous", "channels_last"):
            parser.error(f"--peer-formats: unknown format {f!r} (contiguous, channels_last)")
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    blas, blas_path = blas_library()
    global BLAS_PATH
    BLAS_PATH = blas_path
    set_threads(args.threads)
    print(f"peer: LibTorch {torch.__version__}, {torch.get_num_threads()} threads, BLAS {blas} "
          f"({blas_path})", file=sys.stderr)
    if blas != "openblas":
        message = (f"LibTorch runs on the {blas} BLAS ({blas_path or 'not found'}), not OpenBLAS: "
                   "3-4x slower than its best, no fair peer. Install libopenblas0-pthread "
                   "(tools/install_deps.sh full).")
        if not args.allow_reference_blas:
            sys.exit("bench_peer.py: " + message + " Refusing (--allow-reference-blas overrides).")
        print("WARNING: " + message + " The ratios below flatter us.", file=sys.stderr)

    started = time.strftime("%Y-%m-%d %H:%M:%S")
    load_start = load_average()
    if args.ours_json:
        with open(args.ours_json) as f:
            ours = json.load(f)
    else:
        ours = run_ours(args.seegrasp, args.threads, presets, args.quick, "portable build")
    native = (run_ours(args.native, args.threads, presets, args.quick, "native build")
              if args.native else None)

    ticks, pairs, steps = (50, 10, 1) if args.quick else (200, 30, 3)
    peer = {}
    if "paper" in presets:
        runs = [bench_inference(224, args.threads, ticks, pairs, f) for f in formats]
        for r in runs:
            print("peer inference 224:", r, file=sys.stderr)
        best = {}
        for key in ("tick", "tick_1thread", "pair"):
            r = best_of(runs, key + "_ms_median")
            best.update({k: v for k, v in r.items() if k.startswith(key + "_")})
            best[key + "_format"] = r["format"]
        runs = [bench_training(224, steps, f) for f in formats]
        for r in runs:
            print("peer training 224:", r, file=sys.stderr)
        r = best_of(runs, "train_pairs_per_s", higher_is_better=True)
        best.update({k: v for k, v in r.items() if k != "format"})
        best["train_format"] = r["format"]
        peer["paper"] = best
    if "paper_128" in presets:
        runs = [bench_training(128, steps, f) for f in formats]
        for r in runs:
            print("peer training 128:", r, file=sys.stderr)
        r = best_of(runs, "train_pairs_per_s", higher_is_better=True)
        peer["paper_128"] = dict(r, train_format=r.pop("format"))
    torch.set_num_threads(args.threads)
    profile, profile_lines = (profile_tables(args.seegrasp, args.threads) if args.profile
                              else (None, []))
    load_end = load_average()
    finished = time.strftime("%H:%M:%S")

    o = ours["presets"]
    op = o.get("paper", {})
    pp = peer.get("paper", {})
    one = "one thread" if args.threads != 1 else "the same"
    # (figure, preset, our key, peer key, higher is better, goal text, goal test)
    rows = [
        ("paper tick f32, median (ms)", "paper", "tick_ms_median", "tick_ms_median", False,
         "≤ 9 ms and ≤ 0.5× LibTorch", lambda a, r: a <= 9 and r is not None and r >= 2),
        ("paper tick f32, p99 (ms)", "paper", "tick_ms_p99", "tick_ms_p99", False, "", None),
        ("paper tick bf16 head, median (ms)", "paper", "tick_bf16_ms_median", "tick_ms_median",
         False, "≤ 6.5 ms", lambda a, r: a <= 6.5),
        ("paper tick int8 head, median (ms)", "paper", "tick_int8_ms_median", "tick_ms_median",
         False, "≤ 5 ms", lambda a, r: a <= 5),
        (f"paper tick f32, {one}, p99 (ms)", "paper", "tick_1thread_f32_ms_p99",
         "tick_1thread_ms_p99", False, "≤ 15 ms", lambda a, r: a <= 15),
        (f"paper tick f32, {one}, median (ms)", "paper", "tick_1thread_f32_ms_median",
         "tick_1thread_ms_median", False, "", None),
        (f"paper tick int8 head, {one}, p99 (ms)", "paper", "tick_1thread_int8_ms_p99",
         "tick_1thread_ms_p99", False, "≤ 10 ms", lambda a, r: a <= 10),
        ("paper pair forward, median (ms)", "paper", "pair_ms_median", "pair_ms_median", False,
         "", None),
        ("paper training, batch 256 (pairs/s)", "paper", "train_pairs_per_s", "train_pairs_per_s",
         True, "≥ 52 pairs/s and ≥ 2.7× LibTorch",
         lambda a, r: a >= 52 and r is not None and r >= 2.7),
        ("paper at 128, training (pairs/s)", "paper_128", "train_pairs_per_s",
         "train_pairs_per_s", True, "", None),
        ("quick preset tick, median (ms)", "quick", "tick_ms_median", None, False, "≤ 0.25 ms",
         lambda a, r: a <= 0.25),
    ]
    if args.threads == 1:
        rows = [r for r in rows if "one thread" not in r[0] and ", the same," not in r[0]]
    table = []
    for name, preset, key, peer_key, higher, goal, test in rows:
        a = o.get(preset, {}).get(key)
        if a is None:
            continue
        b = peer.get(preset, {}).get(peer_key) if peer_key else None
        ratio = None if b is None else (a / b if higher else b / a)
        met = "" if test is None else ("met" if test(a, ratio) else "**missed**")
        table.append({"figure": name, "seegrasp": a, "libtorch": b, "ratio": ratio,
                      "goal": goal, "met": met})
    cpu_rows = [("paper tick f32, CPU ms per tick", "paper", "tick_cpu_ms", "tick_cpu_ms"),
                ("paper training, CPU ms per pair", "paper", "train_cpu_ms_per_pair",
                 "train_cpu_ms_per_pair")]
    for name, preset, key, peer_key in cpu_rows:
        a, b = o.get(preset, {}).get(key), peer.get(preset, {}).get(peer_key)
        if a:
            table.append({"figure": name, "seegrasp": a, "libtorch": b,
                          "ratio": None if b is None else b / a, "goal": "", "met": ""})

    comparison = []
    if native:
        n = native["presets"]
        for name, preset, key, _, higher, _, _ in rows:
            a, b = o.get(preset, {}).get(key), n.get(preset, {}).get(key)
            if a is None or b is None:
                continue
            ratio = a / b if higher else b / a  # > 1: the portable build is faster
            comparison.append({"figure": name, "portable": a, "native": b, "ratio": ratio,
                               "met": "met" if ratio >= 0.95 else "**missed**"})

    kernels = op.get("kernels") or o.get("quick", {}).get("kernels")
    convolutions = ", ".join(op.get("convolutions", []))
    lines = [f"`tools/bench_peer.py` {' '.join(sys.argv[1:])}: {started}–{finished}, "
             f"{args.threads} threads, 1-minute load average {load_start:.2f} at the start and "
             f"{load_end:.2f} at the end; seegrasp kernels {kernels}"
             + (f" (convolutions: {convolutions})" if convolutions else "")
             + f"; LibTorch {torch.__version__} on {blas} ({os.path.basename(blas_path)}), "
             f"best of {', '.join(formats)} (tick: {pp.get('tick_format', '–')}, training: "
             f"{pp.get('train_format', '–')}). Ratio > 1: seegrasp faster.", "",
             "| figure | seegrasp | LibTorch | ratio | goal | |", "|---|---|---|---|---|---|"]
    for t in table:
        digits = 3 if t["seegrasp"] < 1 else 2
        lines.append(f"| {t['figure']} | {fmt(t['seegrasp'], digits)} | {fmt(t['libtorch'])} | "
                     + ("–" if t["ratio"] is None else f"{t['ratio']:.2f}×")
                     + f" | {t['goal']} | {t['met']} |")
    if comparison:
        lines += ["", "Portable (kernels chosen at run time) against native (-march=native) build, "
                  "same run; ratio > 1: the portable build is faster; goal: within 5%.", "",
                  "| figure | portable | native | ratio | within 5% |", "|---|---|---|---|---|"]
        for c in comparison:
            digits = 3 if c["portable"] < 1 else 2
            lines.append(f"| {c['figure']} | {fmt(c['portable'], digits)} | "
                         f"{fmt(c['native'], digits)} | {c['ratio']:.3f}× | {c['met']} |")
    lines += profile_lines
    markdown = "\n".join(lines) + "\n"
    print("\n" + markdown, file=sys.stderr)

    report = {"threads": args.threads, "torch_version": torch.__version__, "blas": blas,
              "blas_library": blas_path, "started": started, "finished": finished,
              "load_average_1min": [load_start, load_end], "ours": ours, "native": native,
              "peer": peer, "table": table, "portable_vs_native": comparison,
              "profile": profile}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(markdown)
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
