#!/usr/bin/python3
"""The speed figures of docs/network.md in one run: seegrasp's network beside the same Siamese
AlexNet in LibTorch (Debian's python3-torch on OpenBLAS), doing the same work, timed the same
way, interleaved round by round, with the ratios and the goals.

  /usr/bin/python3 tools/bench_peer.py [--seegrasp build/seegrasp] [--native build-native/seegrasp]
                                       [--threads 2]
                                       [--presets paper,quick] [--rounds 2] [--training-only]
                                       [--quick] [--profile] [--json OUT] [--markdown OUT]

Each round runs, per preset, ours (`seegrasp bench --sections presets --preset P`, one process)
and then the peer. A figure is the best of the rounds, each side at its best; within a round
every figure is repeated until enough samples ran while no thread of the process waited for a
core (the kernel's run-queue wait, /proc/self/task/*/schedstat: another process held it), and a
figure that never got there is marked contended in the table and the JSON.

Ours: the control tick (median, p99, CPU time) with the float32, bf16 and int8 heads on
--threads threads and with the float32 and int8 heads on one thread, the pair forward, and a
training step on 256 pairs (zero gradients + forward/backward + Adam) in fp32 and, where the CPU
has AVX-512 BF16, in bf16 mixed precision.

The peer (torch.set_num_threads and OpenBLAS's own pool both sized, random weights, random
images), at its best over memory formats (NCHW "contiguous" and "channels_last") and, for
training, in float32 and under torch.autocast("cpu", dtype=torch.bfloat16):
  tick            one branch + head at batch 1 under torch.inference_mode(), the target's
                  features and its half of the first layer (W_tgt f_tgt + b) cached, as ours
                  does; on --threads threads and on one
  pair            both branches + head, batch 1
  training        one Adam step on 256 pairs sharing one target image (MSE loss), the target
                  branch run once per batch and its features expanded to the batch, as ours does
With --native, a -DSEEGRASP_NATIVE=ON build of ours runs in every round too, and a second table
compares it with the portable build (kernels chosen at run time).
With --profile a last `seegrasp bench --preset paper --training-only --profile` gives every
stage of our training step with its GFLOP/s against the measured multiply-add peak.

LibTorch must run on OpenBLAS: without libopenblas0-pthread, Debian's torch falls back to the
reference BLAS, 3-4x slower, which is no fair peer. The script refuses to run then unless
--allow-reference-blas is given (and then says so in the report).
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

# The presets as Architecture::paper() and ::quick() define them: channels, side, width, head.
PRESETS = {"paper": (3, 224, 1.0, [4096, 4096, 1024, 256, 64]),
           "quick": (1, 96, 0.25, [512, 256, 128, 64, 32])}
BLAS_PATH = ""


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


def set_threads(n):
    """torch's pool and OpenBLAS's own (the pthread build keeps one torch does not size)."""
    torch.set_num_threads(n)
    if BLAS_PATH and "openblas" in os.path.basename(BLAS_PATH):
        try:
            ctypes.CDLL(BLAS_PATH).openblas_set_num_threads(ctypes.c_int(n))
        except (OSError, AttributeError) as error:
            print(f"WARNING: cannot set OpenBLAS's thread count ({error})", file=sys.stderr)


def percentile(values, q):
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(len(v) - 1, lo + 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


# ---- contention: the same rule as bench/measure.hpp -------------------------------------------
def schedstat():
    """{tid: (cpu ns, run-queue wait ns)} of this process's threads."""
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                cpu, wait = f.read().split()[:2]
            out[tid] = (int(cpu), int(wait))
        except (OSError, ValueError):
            pass
    return out


def repeat_until_clean(fn, wanted, max_samples):
    """Wall ms of each sample, until `wanted` samples without contention (a thread waited for a
    core longer than 2% of the sample and 0.05 ms) or max_samples in all."""
    clean, every, waits, cpus = [], [], [], []
    while len(clean) < wanted and len(every) < max_samples:
        before = schedstat()
        start = time.perf_counter()
        fn()
        ms = (time.perf_counter() - start) * 1000.0
        after = schedstat()
        wait = max([(after[t][1] - before[t][1]) / 1e6 for t in after if t in before] or [0])
        cpus.append(sum((after[t][0] - before[t][0]) / 1e6 for t in after if t in before))
        every.append(ms)
        waits.append(wait)
        if wait <= max(0.05, 0.02 * ms):
            clean.append(ms)
    contended = len(clean) < wanted
    return {"ms": every if contended else clean, "cpu_ms": cpus, "samples": len(every),
            "clean": len(clean), "wanted": wanted, "contended": contended,
            "max_wait_ms": max(waits or [0])}


# ---- the peer ---------------------------------------------------------------------------------
def images(n, side, channels, fmt):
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


def peer_inference(preset, threads, ticks, pairs, fmt_name):
    channels, side, width, hidden = PRESETS[preset]
    fmt = memory_format(fmt_name)
    net = Siamese(channels, width, hidden).eval().to(memory_format=fmt)
    cur, tgt = images(1, side, channels, fmt), images(1, side, channels, fmt)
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
            for _ in range(5):
                tick()
            s = repeat_until_clean(tick, ticks, 5 * ticks)
            key = "tick" if n == threads else "tick_1thread"
            out[key + "_ms_median"] = statistics.median(s["ms"])
            out[key + "_ms_p99"] = percentile(s["ms"], 0.99)
            out[key + "_cpu_ms"] = statistics.median(s["cpu_ms"])
            out[key + "_contention"] = {k: v for k, v in s.items() if k not in ("ms", "cpu_ms")}
        set_threads(threads)
        net(cur, tgt)
        s = repeat_until_clean(lambda: net(cur, tgt), pairs, 4 * pairs)
        out["pair_ms_median"] = statistics.median(s["ms"])
    return out


def peer_training(preset, steps, fmt_name, precision, batch=256):
    channels, side, width, hidden = PRESETS[preset]
    fmt = memory_format(fmt_name)
    net = Siamese(channels, width, hidden).train().to(memory_format=fmt)
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-4)
    cur, tgt = images(batch, side, channels, fmt), images(1, side, channels, fmt)
    labels = torch.rand(batch, 4)
    loss_fn = torch.nn.MSELoss()

    def step():
        # One target branch per batch, its features expanded to every pair: autograd sums the
        # pairs' gradients into it, the exact gradient of the batch with the target repeated.
        optimiser.zero_grad()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16"):
            f_tgt = net.branch(tgt).expand(batch, -1)
            x = torch.cat([net.branch(cur), f_tgt], dim=1)
            y = head(net, x)
        loss = loss_fn(y.float(), labels)
        loss.backward()
        optimiser.step()

    step()
    s = repeat_until_clean(step, steps, 4 * steps)
    ms = statistics.median(s["ms"])
    return {"format": fmt_name, "batch": batch, "step_ms_median": ms,
            "pairs_per_s": batch / (ms / 1000.0),
            "cpu_ms_per_pair": statistics.median(s["cpu_ms"]) / batch,
            "contention": {k: v for k, v in s.items() if k not in ("ms", "cpu_ms")}}


def best(runs, key, higher=False):
    """The best run by key, preferring uncontended ones."""
    def contended(r):
        c = r.get("contention") or r.get(key.rsplit("_ms", 1)[0] + "_contention") or {}
        return bool(c.get("contended"))
    clean = [r for r in runs if not contended(r)] or runs
    return (max if higher else min)(clean, key=lambda r: r[key])


def run_peer(preset, args, formats):
    ticks, pairs, steps = (50, 10, 1) if args.quick else (200, 30, 3)
    out = {}
    if preset == "paper" and not args.training_only:
        runs = [peer_inference(preset, args.threads, ticks, pairs, f) for f in formats]
        for key in ("tick", "tick_1thread", "pair"):
            r = best(runs, key + "_ms_median")
            out.update({k: v for k, v in r.items() if k.startswith(key + "_")})
            out[key + "_format"] = r["format"]
    for precision in ("fp32", "bf16"):
        runs = [peer_training(preset, steps, f, precision) for f in formats]
        for r in runs:
            print(f"peer {preset} training {precision} {r['format']}: {r['pairs_per_s']:.1f} "
                  f"pairs/s{' (contended)' if r['contention']['contended'] else ''}",
                  file=sys.stderr)
        out["train_" + precision] = best(runs, "pairs_per_s", higher=True)
    return out


# ---- ours ---------------------------------------------------------------------------------------
def run_ours(binary, preset, args, profile=False):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "ours.json")
        command = [binary, "bench", "--sections", "presets", "--preset", preset, "--threads",
                   str(args.threads), "--json", out]
        if args.quick:
            command.append("--quick")
        if args.training_only or profile:
            command.append("--training-only")
        if profile:
            command.append("--profile")
        print("running", " ".join(command), file=sys.stderr)
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            report = json.load(f)
    return report["presets"][preset], report.get("kernels")


def best_ours(rounds):
    """Each figure of our report at its best over the rounds (uncontended rounds first)."""
    merged = {}
    for key in rounds[0]:
        values = [r[key] for r in rounds if key in r]
        if key == "train":
            merged[key] = {p: best([r[key][p] for r in rounds], "pairs_per_s", higher=True)
                           for p in values[0]}
        elif key.endswith("_ms_median") or key.endswith("_ms_p99"):
            figure = key.rsplit("_ms_", 1)[0]
            candidates = [r for r in rounds if key in r]
            merged[key] = best(candidates, figure + "_ms_median")[key]
        else:
            merged[key] = values[-1]
    return merged


# ---- the report ---------------------------------------------------------------------------------
def training_rows(o, p):
    """(figure, ours, peer, contended, goal, test) for the training figures."""
    rows = []
    for preset, goals in (("paper", {("bf16", "fp32"): 2.0, ("bf16", "bf16"): 1.3,
                                     ("fp32", "fp32"): 1.5}),
                          ("quick", {("fp32", "fp32"): 2.5, ("bf16", "bf16"): 2.5})):
        ours, peer = o.get(preset, {}).get("train", {}), p.get(preset, {})
        for (mine, theirs), goal in goals.items():
            a, b = ours.get(mine), peer.get("train_" + theirs)
            if a is None or b is None:
                continue
            contended = a["contention"]["contended"] or b["contention"]["contended"]
            rows.append((f"{preset} training, ours {mine} vs LibTorch {theirs} (pairs/s)",
                         a["pairs_per_s"], b["pairs_per_s"], True, contended,
                         f"≥ {goal}× LibTorch {theirs}", lambda x, r, g=goal: r >= g))
            # The same work in CPU time (all threads, spinning at barriers included): steadier
            # than wall time where another process takes cores.
            rows.append((f"{preset} training, ours {mine} vs LibTorch {theirs}, CPU ms per pair",
                         a["cpu_ms_per_pair"], b["cpu_ms_per_pair"], False, False, "", None))
    return rows


def tick_rows(o, p, threads):
    op, pp = o.get("paper", {}), p.get("paper", {})
    one = "one thread" if threads != 1 else "the same"
    rows = []
    for name, key, peer_key, goal, test in (
            ("paper tick f32, median (ms)", "tick_ms_median", "tick_ms_median", "", None),
            ("paper tick f32, p99 (ms)", "tick_ms_p99", "tick_ms_p99", "", None),
            ("paper tick bf16 head, median (ms)", "tick_bf16_ms_median", "tick_ms_median", "",
             None),
            ("paper tick int8 head, median (ms)", "tick_int8_ms_median", "tick_ms_median", "",
             None),
            (f"paper tick f32, {one}, p99 (ms)", "tick_1thread_f32_ms_p99",
             "tick_1thread_ms_p99", "≤ 15 ms", lambda a, r: a <= 15),
            (f"paper tick int8 head, {one}, p99 (ms)", "tick_1thread_int8_ms_p99",
             "tick_1thread_ms_p99", "≤ 10 ms", lambda a, r: a <= 10),
            ("paper pair forward, median (ms)", "pair_ms_median", "pair_ms_median", "", None)):
        if key not in op:
            continue
        figure = key.rsplit("_ms_", 1)[0]
        contended = bool(op.get(figure + "_contention", {}).get("contended"))
        rows.append((name, op[key], pp.get(peer_key), False, contended, goal, test))
    return rows


def table(rows):
    out = []
    for name, a, b, higher, contended, goal, test in rows:
        ratio = None if b is None else (a / b if higher else b / a)
        met = "" if test is None else ("met" if test(a, ratio) else "**missed**")
        out.append({"figure": name, "seegrasp": a, "libtorch": b, "ratio": ratio, "goal": goal,
                    "met": met, "contended": contended})
    return out


def profile_lines(profile):
    """Our training step's stages (fp32 and bf16) with GFLOP/s against the measured peak."""
    lines = []
    for precision, entry in profile.get("train", {}).items():
        p = entry.get("profile")
        if not p:
            continue
        lines += ["", f"Our paper training step, {precision}, {p['threads']} threads, mean of "
                  f"{p['calls']} step(s); GFLOP/s from each stage's CPU time (mean over the "
                  f"threads) against the measured {precision} peak {p['peak_gflops']:.0f} GFLOP/s "
                  "(operations counted as direct convolutions and dense products):", "",
                  "| stage | wall ms | CPU ms | GFLOP/s | of peak | held off a core |",
                  "|---|---|---|---|---|---|"]
        for st in p["stages"]:
            rate = f"{st['gflops']:.0f}" if "gflops" in st else "–"
            share = f"{100 * st['share_of_peak']:.0f}%" if "share_of_peak" in st else "–"
            lines.append(f"| {st['stage']} | {st['wall_ms']:.1f} | {st['cpu_ms']:.1f} | {rate} | "
                         f"{share} | {'yes' if st['contended'] else ''} |")
        lines.append(f"| whole step (optimiser excluded) | {p['call_wall_ms']:.1f} | | | | |")
    return lines


def markdown(args, meta, rows, profile):
    lines = [f"`tools/bench_peer.py` {' '.join(sys.argv[1:])}: {meta['started']}–"
             f"{meta['finished']}, {args.threads} threads, {args.rounds} round(s) interleaved, "
             f"1-minute load average {meta['load'][0]:.2f} at the start and {meta['load'][1]:.2f} "
             f"at the end; seegrasp kernels {meta['kernels']}; LibTorch {torch.__version__} on "
             f"{meta['blas']} ({os.path.basename(meta['blas_path'])}), best of "
             f"{', '.join(meta['formats'])}. Ratio > 1: seegrasp faster. A contended figure "
             "had too few samples without run-queue wait.", "",
             "| figure | seegrasp | LibTorch | ratio | goal | | contended |",
             "|---|---|---|---|---|---|---|"]
    for t in rows:
        digits = 3 if t["seegrasp"] < 1 else 2
        lib = "–" if t["libtorch"] is None else f"{t['libtorch']:.2f}"
        ratio = "–" if t["ratio"] is None else f"{t['ratio']:.2f}×"
        lines.append(f"| {t['figure']} | {t['seegrasp']:.{digits}f} | {lib} | {ratio} | "
                     f"{t['goal']} | {t['met']} | {'yes' if t['contended'] else ''} |")
    return "\n".join(lines + (profile_lines(profile) if profile else [])) + "\n"


def native_table(ours, native):
    """Portable against native build, per figure both have; goal: within 5%."""
    if not native:
        return ""
    lines = ["", "Portable (kernels chosen at run time) against native (-march=native) build, "
             "same rounds; ratio > 1: the portable build is faster; goal: within 5%.", "",
             "| figure | portable | native | ratio | within 5% |", "|---|---|---|---|---|"]
    for preset, n in native.items():
        o = ours[preset]
        figures = [(f"{preset} {k}", o[k], n[k], False) for k in sorted(o)
                   if k.endswith("_ms_median") and k in n]
        for precision in o.get("train", {}):
            if precision in n.get("train", {}):
                figures.append((f"{preset} training {precision} (pairs/s)",
                                o["train"][precision]["pairs_per_s"],
                                n["train"][precision]["pairs_per_s"], True))
        for name, a, b, higher in figures:
            ratio = a / b if higher else b / a
            lines.append(f"| {name} | {a:.3f} | {b:.3f} | {ratio:.3f}× | "
                         f"{'yes' if ratio >= 0.95 else '**no**'} |")
    return "\n".join(lines) + "\n"


def parse_args():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seegrasp", default=os.path.join(root, "build", "seegrasp"))
    parser.add_argument("--native", help="a -DSEEGRASP_NATIVE=ON build's seegrasp, compared with "
                        "--seegrasp in the same rounds")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--presets", default="paper,quick",
                        help="presets to run, comma-separated: paper, quick")
    parser.add_argument("--rounds", type=int, default=2,
                        help="ours then the peer, this many times; each figure is the best round")
    parser.add_argument("--peer-formats", default="contiguous,channels_last",
                        help="LibTorch memory formats to try; the best of each figure is kept")
    parser.add_argument("--training-only", action="store_true", help="no tick figures")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--profile", action="store_true",
                        help="finally profile our paper training step per stage")
    parser.add_argument("--json", help="write the combined report here")
    parser.add_argument("--markdown", help="write the figures table (markdown) here")
    parser.add_argument("--report-from", help="only print the tables of an earlier run's --json")
    parser.add_argument("--allow-reference-blas", action="store_true",
                        help="run even when torch is not on OpenBLAS (the report says so)")
    args = parser.parse_args()
    args.preset_list = [p for p in args.presets.split(",") if p]
    for p in args.preset_list:
        if p not in PRESETS:
            parser.error(f"--presets: unknown preset {p!r} (paper, quick)")
    args.formats = [f for f in args.peer_formats.split(",") if f]
    for f in args.formats:
        if f not in ("contiguous", "channels_last"):
            parser.error(f"--peer-formats: unknown format {f!r} (contiguous, channels_last)")
    return args


def load_average():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def report_from(args):
    """The tables of an earlier run, from its --json."""
    with open(args.report_from) as f:
        old = json.load(f)
    args.threads = old["threads"]
    args.rounds = len(next(iter(old["ours_rounds"].values())))
    ours, peer = old["ours"], old["peer"]
    rows = table(training_rows(ours, peer) + tick_rows(ours, peer, args.threads))
    sys.stdout.write(markdown(args, old["meta"], rows, old.get("profile")) +
                     native_table(ours, old.get("native") or {}))


def main():
    global BLAS_PATH
    args = parse_args()
    if args.report_from:
        return report_from(args)
    torch.manual_seed(0)
    blas, BLAS_PATH = blas_library()
    set_threads(args.threads)
    print(f"peer: LibTorch {torch.__version__}, {torch.get_num_threads()} threads, BLAS {blas} "
          f"({BLAS_PATH})", file=sys.stderr)
    if blas != "openblas":
        message = (f"LibTorch runs on the {blas} BLAS ({BLAS_PATH or 'not found'}), not OpenBLAS: "
                   "3-4x slower than its best, no fair peer. Install libopenblas0-pthread "
                   "(tools/install_deps.sh full).")
        if not args.allow_reference_blas:
            sys.exit("bench_peer.py: " + message + " Refusing (--allow-reference-blas overrides).")
        print("WARNING: " + message + " The ratios below flatter us.", file=sys.stderr)
    meta = {"started": time.strftime("%Y-%m-%d %H:%M:%S"), "blas": blas, "blas_path": BLAS_PATH,
            "formats": args.formats}
    load_start = load_average()
    ours_rounds = {p: [] for p in args.preset_list}
    native_rounds = {p: [] for p in args.preset_list}
    peer_rounds = {p: [] for p in args.preset_list}
    kernels = None
    for _ in range(args.rounds):
        for preset in args.preset_list:
            report, kernels = run_ours(args.seegrasp, preset, args)
            ours_rounds[preset].append(report)
            if args.native:
                native_rounds[preset].append(run_ours(args.native, preset, args)[0])
            peer_rounds[preset].append(run_peer(preset, args, args.formats))
    ours = {p: best_ours(r) for p, r in ours_rounds.items()}
    native = {p: best_ours(r) for p, r in native_rounds.items() if r}
    peer = {}
    for p, rounds in peer_rounds.items():
        peer[p] = dict(rounds[-1])
        for precision in ("fp32", "bf16"):
            peer[p]["train_" + precision] = best([r["train_" + precision] for r in rounds],
                                                 "pairs_per_s", higher=True)
    profile = run_ours(args.seegrasp, "paper", args, profile=True)[0] if args.profile else None
    meta.update(finished=time.strftime("%H:%M:%S"), load=[load_start, load_average()],
                kernels=kernels)
    rows = table(training_rows(ours, peer) +
                 ([] if args.training_only else tick_rows(ours, peer, args.threads)))
    text = markdown(args, meta, rows, profile) + native_table(ours, native)
    print("\n" + text, file=sys.stderr)
    report = {"threads": args.threads, "torch_version": torch.__version__, "meta": meta,
              "ours_rounds": ours_rounds, "peer_rounds": peer_rounds, "ours": ours, "peer": peer,
              "table": rows, "profile": profile, "native": native}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
