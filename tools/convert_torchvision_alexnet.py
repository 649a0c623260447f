#!/usr/bin/python3
"""Converts torchvision AlexNet weights (a .pth state dict) into a seegrasp model file.

  /usr/bin/python3 tools/convert_torchvision_alexnet.py alexnet.pth model.safetensors
      [--pixel-format rgb|gray] [--input-size 224] [--head 4096,4096,1024,256,64] [--seed 0]

The branch takes torchvision's `features.{0,3,6,8,10}` as they are (the names are the same). For a
gray model conv 1's filters are summed over R, G and B: on a gray image (R = G = B) that gives the
same response as the RGB filters. The classifier is dropped; the head (`head.*`) is initialised
as torch.nn.Linear does (uniform in +-1/sqrt(fan_in), from --seed) for training from there.
ImageNet's normalisation is recorded (mean 0.485/0.456/0.406, std 0.229/0.224/0.225; for gray
their averages), since the pretrained filters expect it. Width multiplier 1 only (that is what
torchvision ships). Offline: pass a file you already have; nothing is downloaded.
Run with Debian's interpreter (python3-torch).
"""
import argparse
import json
import os
import struct
import sys

import torch

CONVS = [0, 3, 6, 8, 10]
SHAPES = {0: (64, 3, 11, 11), 3: (192, 64, 5, 5), 6: (384, 192, 3, 3), 8: (256, 384, 3, 3),
          10: (256, 256, 3, 3)}
MEAN, STD = [0.485, 0.456, 0.406], [0.229, 0.224, 0.225]


def write_safetensors(path, tensors, metadata):
    header = {"__metadata__": metadata}
    offset, blobs = 0, []
    for name, t in tensors:
        raw = t.detach().contiguous().to(torch.float32).numpy().astype("<f4").tobytes()
        header[name] = {"dtype": "F32", "shape": list(t.shape), "data_offsets": [offset, offset + len(raw)]}
        offset += len(raw)
        blobs.append(raw)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    tmp = path + ".tmp-%d" % os.getpid()
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(blobs))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("pth")
    p.add_argument("out")
    p.add_argument("--pixel-format", choices=["rgb", "gray"], default="rgb")
    p.add_argument("--input-size", type=int, default=224)
    p.add_argument("--head", default="4096,4096,1024,256,64", help="hidden widths, comma-separated")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    state = torch.load(a.pth, map_location="cpu")
    if isinstance(state, torch.nn.Module):
        state = state.state_dict()
    tensors = []
    for i in CONVS:
        w, b = state.get(f"features.{i}.weight"), state.get(f"features.{i}.bias")
        if w is None or b is None:
            sys.exit(f"{a.pth}: features.{i}.weight/bias missing: not a torchvision AlexNet state dict")
        if tuple(w.shape) != SHAPES[i]:
            sys.exit(f"{a.pth}: features.{i}.weight has shape {list(w.shape)}, expected {list(SHAPES[i])}")
        if i == 0 and a.pixel_format == "gray":
            w = w.sum(dim=1, keepdim=True)
        if not (torch.isfinite(w).all() and torch.isfinite(b).all()):
            sys.exit(f"{a.pth}: features.{i} has non-finite values")
        tensors += [(f"features.{i}.weight", w), (f"features.{i}.bias", b)]

    torch.manual_seed(a.seed)
    hidden = [int(h) for h in a.head.split(",") if h]
    widths = [2 * 256 * 36] + hidden + [4]
    for l in range(len(widths) - 1):
        layer = torch.nn.Linear(widths[l], widths[l + 1])
        tensors += [(f"head.{l}.weight", layer.weight), (f"head.{l}.bias", layer.bias)]

    gray = a.pixel_format == "gray"
    metadata = {
        "seegrasp_format": "1",
        "input_size": str(a.input_size),
        "pixel_format": a.pixel_format,
        "width_multiplier": "1",
        "head_hidden": json.dumps(hidden, separators=(",", ":")),
        "dropout": "0",
        "input_mean": json.dumps([sum(MEAN) / 3] if gray else MEAN),
        "input_std": json.dumps([sum(STD) / 3] if gray else STD),
        "converted_from": os.path.basename(a.pth),
    }
    write_safetensors(a.out, tensors, metadata)
    print(f"{a.out}: AlexNet features from {a.pth} ({a.pixel_format}), head {widths}")


if __name__ == "__main__":
    main()
