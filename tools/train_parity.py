#!/usr/bin/python3
"""Trains the seegrasp network in PyTorch and compares the weights with `seegrasp train`.

Both start from the same initial weights (drawn here by torch, saved as a PyTorch-style
safetensors file) and see the same batches (--no-shuffle: demos in mask/train order, samples in
order, the last batch of an epoch short; dropout 0), with the learning rate stepped once per epoch.
The comparison is on the weight *updates*: for every tensor,
    rel = |(w_seegrasp - w0) - (w_torch - w0)| / |w_torch - w0|      (Euclidean norms)
after a few SGD steps and a few Adam steps.

  /usr/bin/python3 tools/train_parity.py compare --seegrasp build/seegrasp [--size 96 ...]
      makes a dataset and an init file in a temporary folder, trains both ways, prints the
      relative errors and exits 1 if one is above --tolerance (1e-3).
  /usr/bin/python3 tools/train_parity.py golden tests/train/golden
      writes the small version that ctest checks without torch (train_parity_test): parity.h5,
      init.safetensors, sgd.safetensors, adam.safetensors and parity.json (the settings and
      torch's per-step losses). 64x64 gray, width x0.125, head 16: about 1 MB in all.

Run with Debian's interpreter (python3-torch, python3-h5py, numpy). Nothing is downloaded.
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

import h5py
import numpy as np
import torch

BASE_CHANNELS = [64, 192, 384, 256, 256]
ACTION_MIN = [-0.2, -0.2, -0.3, 0.0]
ACTION_MAX = [0.2, 0.2, 0.3, 0.08]


# ---- the network, as include/seegrasp/nn/architecture.hpp describes it ------------------------

def channels(width):
    # C++ lround: halves away from zero (Python's round() would round them to even).
    return [max(1, int(math.floor(b * width + 0.5))) for b in BASE_CHANNELS]


class Siamese(torch.nn.Module):
    def __init__(self, in_channels, width, hidden):
        super().__init__()
        c = channels(width)
        # Indices as torchvision's AlexNet `features`, so the state_dict names are ours.
        self.features = torch.nn.Sequential(
            torch.nn.Conv2d(in_channels, c[0], 11, stride=4, padding=2), torch.nn.ReLU(),
            torch.nn.MaxPool2d(3, 2),
            torch.nn.Conv2d(c[0], c[1], 5, padding=2), torch.nn.ReLU(), torch.nn.MaxPool2d(3, 2),
            torch.nn.Conv2d(c[1], c[2], 3, padding=1), torch.nn.ReLU(),
            torch.nn.Conv2d(c[2], c[3], 3, padding=1), torch.nn.ReLU(),
            torch.nn.Conv2d(c[3], c[4], 3, padding=1), torch.nn.ReLU(), torch.nn.MaxPool2d(3, 2))
        self.pool = torch.nn.AdaptiveAvgPool2d(6)
        widths = [2 * c[4] * 36] + list(hidden) + [4]
        self.head = torch.nn.ModuleList(
            torch.nn.Linear(widths[i], widths[i + 1]) for i in range(len(widths) - 1))

    def branch(self, x):
        return torch.flatten(self.pool(self.features(x)), 1)

    def forward(self, current, target):
        y = torch.cat([self.branch(current), self.branch(target)], dim=1)
        for i, layer in enumerate(self.head):
            y = layer(y)
            if i + 1 < len(self.head):
                y = torch.relu(y)
        return y


def to_input(images):
    """uint8 N x H x W x C -> float N x C x H x W in [0, 1] (identity input normalisation)."""
    return torch.from_numpy(images).permute(0, 3, 1, 2).contiguous().float() / 255.0


# ---- safetensors --------------------------------------------------------------------------------

def write_safetensors(path, tensors, metadata=None):
    header, blobs, offset = {}, [], 0
    if metadata:
        header["__metadata__"] = metadata
    for name, t in tensors:
        raw = t.detach().contiguous().float().numpy().astype("<f4").tobytes()
        header[name] = {"dtype": "F32", "shape": list(t.shape),
                        "data_offsets": [offset, offset + len(raw)]}
        offset += len(raw)
        blobs.append(raw)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(blobs))


def read_safetensors(path):
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(n))
        buffer = f.read()
    out = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        assert info["dtype"] == "F32", name
        a, b = info["data_offsets"]
        out[name] = np.frombuffer(buffer[a:b], dtype="<f4").reshape(info["shape"])
    return out


# ---- the dataset, in the layout of include/seegrasp/dataset/layout.hpp -------------------------

def disc(side, cx, cy, r):
    y, x = np.mgrid[0:side, 0:side]
    d = np.hypot(x + 0.5 - cx, y + 0.5 - cy) - r
    return np.clip(0.5 - d, 0.0, 1.0)


def write_dataset(path, side, lengths, train_order, valid, rng):
    """Demos of a disc at random places; the label is a function of where it is. Demo 2 has a
    smaller target disc than the others, so batches that span it have per-pair targets."""
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["format"] = np.bytes_("seegrasp-dataset")
        data.attrs["version"] = np.int64(1)
        data.attrs["total"] = np.int64(sum(lengths))
        data.attrs["env_args"] = np.bytes_('{"tool": "train_parity.py"}')
        data.attrs["action_names"] = np.array([b"vx", b"vy", b"vz", b"width"], dtype="S5")
        data.attrs["action_min"] = np.array(ACTION_MIN, dtype=np.float64)
        data.attrs["action_max"] = np.array(ACTION_MAX, dtype=np.float64)
        for i, n in enumerate(lengths):
            g = data.create_group("demo_%d" % i)
            g.attrs["num_samples"] = np.int64(n)
            g.attrs["ball_radius"] = np.float64(0.03)
            u = rng.uniform(size=(n, 3))
            images = np.stack([disc(side, side * (0.2 + 0.6 * a), side * (0.2 + 0.6 * b),
                                    2 + c * side / 5) for a, b, c in u])
            images = np.rint(images * 255).astype(np.uint8)[..., None]
            g.create_dataset("obs/current_image", data=images, chunks=(1, side, side, 1),
                             compression="gzip", compression_opts=1)
            target = disc(side, side / 2, side / 2, side / (5 if i == 2 else 4))
            g.create_dataset("target_image", data=np.rint(target * 255).astype(np.uint8)[..., None])
            labels = np.concatenate([u, 1 - u[:, 2:3]], axis=1).astype(np.float32)
            g.create_dataset("actions", data=labels)
            g.create_dataset("states/joint_positions", data=np.zeros((n, 7)))
            pose = np.zeros((n, 7))
            pose[:, 6] = 1
            g.create_dataset("states/tcp_pose", data=pose)
            g.create_dataset("states/camera_pose", data=pose)
            g.create_dataset("states/ball_position", data=np.zeros((n, 3)))
            g.create_dataset("states/command", data=np.zeros((n, 4)))
            g.create_dataset("states/time", data=0.04 * np.arange(n, dtype=np.float64))
        mask = f.create_group("mask")
        mask.create_dataset("train", data=np.array([b"demo_%d" % i for i in train_order], dtype="S8"))
        mask.create_dataset("valid", data=np.array([b"demo_%d" % i for i in valid], dtype="S8"))


def load_train_samples(path):
    """The --no-shuffle order: demos in mask/train order, samples in order."""
    with h5py.File(path, "r") as f:
        order = [s.decode() for s in f["mask/train"][:]]
        current, target, labels = [], [], []
        for name in order:
            g = f["data/" + name]
            n = int(g.attrs["num_samples"])
            current.append(g["obs/current_image"][()])
            target.append(np.repeat(g["target_image"][()][None], n, axis=0))
            labels.append(g["actions"][()])
    return np.concatenate(current), np.concatenate(target), np.concatenate(labels)


# ---- training ----------------------------------------------------------------------------------

def train_torch(init, dataset, settings, optimizer):
    """`settings`: batch, steps, lr, lr_gamma, lr_step. Returns (state_dict, per-step losses)."""
    torch.set_num_threads(1)
    net = init_network(init, settings)
    current, target, labels = load_train_samples(dataset)
    n, batch = len(labels), settings["batch"]
    per_epoch = (n + batch - 1) // batch
    if optimizer == "sgd":
        opt = torch.optim.SGD(net.parameters(), lr=settings["lr"])
    else:
        opt = torch.optim.Adam(net.parameters(), lr=settings["lr"])
    losses = []
    for step in range(settings["steps"]):
        epoch = step // per_epoch
        # StepLR stepped once per epoch (the paper's code stepped it per batch: a bug).
        for group in opt.param_groups:
            group["lr"] = settings["lr"] * settings["lr_gamma"] ** (epoch // settings["lr_step"])
        first = (step % per_epoch) * batch
        sl = slice(first, min(n, first + batch))
        out = net(to_input(current[sl]), to_input(target[sl]))
        loss = torch.nn.functional.mse_loss(out, torch.from_numpy(labels[sl]))
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss))
    return {k: v.detach().numpy().copy() for k, v in net.state_dict().items()}, losses


def init_network(init, settings):
    net = Siamese(settings["channels"], settings["width"], settings["hidden"])
    weights = read_safetensors(init)
    net.load_state_dict({k: torch.from_numpy(v.copy()) for k, v in weights.items()})
    return net


def make_inputs(folder, settings, seed):
    torch.manual_seed(seed)
    rng = np.random.RandomState(seed)
    dataset = os.path.join(folder, "parity.h5")
    write_dataset(dataset, settings["size"], settings["lengths"], settings["train_order"],
                  settings["valid"], rng)
    net = Siamese(settings["channels"], settings["width"], settings["hidden"])
    init = os.path.join(folder, "init.safetensors")
    # PyTorch-style: no seegrasp metadata, so the trainer takes the architecture from the shapes.
    write_safetensors(init, list(net.state_dict().items()), {"format": "pt"})
    return dataset, init


def relative_errors(w0, ours, theirs):
    out = {}
    for name in w0:
        d_ours = ours[name].astype(np.float64) - w0[name]
        d_theirs = theirs[name].astype(np.float64) - w0[name]
        norm = np.linalg.norm(d_theirs)
        out[name] = float(np.linalg.norm(d_ours - d_theirs) / norm) if norm > 0 else float(
            np.linalg.norm(d_ours))
    return out


def run_seegrasp(binary, dataset, init, run, settings, optimizer):
    cmd = [binary, "train", "--dataset", dataset, "--out", run, "--init", init,
           "--optimizer", optimizer, "--lr", repr(settings["lr"]),
           "--lr-step", str(settings["lr_step"]), "--lr-gamma", repr(settings["lr_gamma"]),
           "--batch", str(settings["batch"]), "--steps", str(settings["steps"]),
           "--dropout", "0", "--no-shuffle", "--log-every", "1", "--threads", "1",
           # PyTorch's float32 arithmetic (bf16 would be the default on AVX-512 BF16 CPUs)
           "--precision", "fp32"]
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    return read_safetensors(os.path.join(run, "last.safetensors"))


def settings_from(a):
    return {"size": a.size, "channels": 1, "width": a.width,
            "hidden": [int(h) for h in a.head.split(",") if h],
            "lengths": [int(n) for n in a.lengths.split(",")],
            "train_order": [2, 0, 1], "valid": [3],
            "batch": a.batch, "steps": a.steps, "lr_step": 1, "lr_gamma": 0.5,
            "lr": {"sgd": a.sgd_lr, "adam": a.adam_lr}}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="mode", required=True)
    for name in ("compare", "golden"):
        s = sub.add_parser(name)
        s.add_argument("--size", type=int, default=64, help="image side, pixels (>= 63)")
        s.add_argument("--width", type=float, default=0.125, help="branch width multiplier")
        s.add_argument("--head", default="16", help="hidden layer widths, comma-separated")
        s.add_argument("--lengths", default="5,7,6,4",
                       help="samples per demo; demos 2, 0, 1 train (in that order), 3 validates")
        s.add_argument("--batch", type=int, default=8)
        s.add_argument("--steps", type=int, default=6, help="optimiser steps (2 epochs by default)")
        s.add_argument("--sgd-lr", type=float, default=0.05)
        s.add_argument("--adam-lr", type=float, default=1e-3)
        s.add_argument("--seed", type=int, default=1)
        if name == "compare":
            s.add_argument("--seegrasp", required=True, help="the seegrasp binary")
            s.add_argument("--tolerance", type=float, default=1e-3)
        else:
            s.add_argument("folder")
    a = p.parse_args()
    st = settings_from(a)

    if a.mode == "golden":
        os.makedirs(a.folder, exist_ok=True)
        dataset, init = make_inputs(a.folder, st, a.seed)
        summary = {"settings": st, "losses": {}}
        for opt in ("sgd", "adam"):
            s = dict(st, lr=st["lr"][opt])
            weights, losses = train_torch(init, dataset, s, opt)
            write_safetensors(os.path.join(a.folder, opt + ".safetensors"),
                              [(k, torch.from_numpy(v)) for k, v in weights.items()])
            summary["losses"][opt] = losses
        with open(os.path.join(a.folder, "parity.json"), "w") as f:
            json.dump(summary, f, indent=1)
        print("wrote", a.folder, summary["losses"])
        return 0

    worst = 0.0
    with tempfile.TemporaryDirectory() as folder:
        dataset, init = make_inputs(folder, st, a.seed)
        w0 = {k: v.astype(np.float64) for k, v in read_safetensors(init).items()}
        for opt in ("sgd", "adam"):
            s = dict(st, lr=st["lr"][opt])
            theirs, losses = train_torch(init, dataset, s, opt)
            ours = run_seegrasp(a.seegrasp, dataset, init, os.path.join(folder, opt), s, opt)
            errors = relative_errors(w0, ours, theirs)
            top = max(errors.values())
            worst = max(worst, top)
            print("%s, %d steps: largest relative error of the updates %.3g (%s)" %
                  (opt, s["steps"], top, max(errors, key=errors.get)))
            for name, e in errors.items():
                print("  %-20s %.3g" % (name, e))
    print("PASS" if worst <= a.tolerance else "FAIL", "(tolerance %g)" % a.tolerance)
    return 0 if worst <= a.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
