#!/usr/bin/python3
"""Golden files for tests/nn/golden_test.cpp: the Siamese AlexNet built independently in PyTorch.

For each variant (RGB 64x64 with ImageNet mean/std, gray 96x96 without) this builds the network
in torch at a reduced width (x0.0625: 4/12/24/16/16 channels) with a small head, initialises it
with torch's defaults from a fixed seed, runs a batch of 3 pairs that share one target image, and
writes into tests/nn/golden/:

  torch_model_<v>.safetensors   the state_dict, torchvision names, no metadata (as a PyTorch user
                                would save it): `seegrasp predict` must read it as it is
  golden_<v>.safetensors        inputs (uint8 values stored as BF16, exact), labels, outputs,
                                loss, gradients (grad.<name>), the gradients under
                                torch.autocast("cpu", dtype=torch.bfloat16) (bf16grad.<name>:
                                how far torch's own bf16 training is from float32 here),
                                weights after one SGD step (sgd.<name>) and after one Adam step
                                (adam.<name>)
  <v>_current0.png, <v>_target.png   the first pair as images, for the CLI test

Debian 12 has no `safetensors` package: files are laid out by hand (8-byte little-endian header
length, JSON header padded to 8 bytes, tensor bytes). Run with Debian's interpreter, which has
python3-torch and python3-opencv:  /usr/bin/python3 tools/make_nn_golden.py
"""
import argparse
import json
import math
import os
import struct

import cv2
import numpy as np
import torch
import torch.nn as nn

ALEXNET = (64, 192, 384, 256, 256)
VARIANTS = {
    # name: (channels, side, width multiplier, hidden widths, mean, std, seed)
    "rgb": (3, 64, 0.0625, [16, 8], [0.485, 0.456, 0.406], [0.229, 0.224, 0.225], 1),
    "gray": (1, 96, 0.0625, [16, 8], [0.0], [1.0], 2),
}
BATCH = 3
SGD_LR = 0.1
ADAM_LR = 1e-3


def scaled(multiplier):
    # C++ std::lround: halves away from zero (Python's round() would go to even).
    return [max(1, int(math.floor(c * multiplier + 0.5))) for c in ALEXNET]


class Siamese(nn.Module):
    def __init__(self, in_channels, multiplier, hidden):
        super().__init__()
        c = scaled(multiplier)
        # torchvision.models.alexnet().features, layer for layer.
        self.features = nn.Sequential(
            nn.Conv2d(in_channels, c[0], kernel_size=11, stride=4, padding=2),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
            nn.Conv2d(c[0], c[1], kernel_size=5, padding=2),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
            nn.Conv2d(c[1], c[2], kernel_size=3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(c[2], c[3], kernel_size=3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(c[3], c[4], kernel_size=3, padding=1),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
        )
        self.avgpool = nn.AdaptiveAvgPool2d((6, 6))
        widths = [2 * c[4] * 36] + list(hidden) + [4]
        self.head = nn.ModuleList(nn.Linear(widths[i], widths[i + 1]) for i in range(len(widths) - 1))

    def branch(self, x):
        return torch.flatten(self.avgpool(self.features(x)), 1)

    def forward(self, current, target):
        x = torch.cat([self.branch(current), self.branch(target)], dim=1)
        for i, layer in enumerate(self.head):
            x = layer(x)
            if i + 1 < len(self.head):
                x = torch.relu(x)
        return x


def to_input(images_hwc, mean, std):
    x = torch.from_numpy(images_hwc).permute(0, 3, 1, 2).float() / 255.0
    m = torch.tensor(mean).view(1, -1, 1, 1)
    s = torch.tensor(std).view(1, -1, 1, 1)
    return (x - m) / s


def bf16_bytes(array):
    """float32 -> bfloat16 bits; only used for uint8 values, which bf16 holds exactly."""
    f = np.ascontiguousarray(array, dtype=np.float32)
    bits = (f.view(np.uint32) >> 16).astype("<u2")
    assert np.array_equal((bits.astype(np.uint32) << 16).view(np.float32), f)
    return bits.tobytes()


def write_safetensors(path, tensors, metadata=None):
    """tensors: list of (name, dtype, shape, raw bytes), written in this order."""
    header = {}
    if metadata:
        header["__metadata__"] = metadata
    offset = 0
    for name, dtype, shape, raw in tensors:
        header[name] = {"dtype": dtype, "shape": list(shape), "data_offsets": [offset, offset + len(raw)]}
        offset += len(raw)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path + ".tmp", "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(t[3] for t in tensors))
    os.replace(path + ".tmp", path)


def f32(name, tensor):
    a = tensor.detach().contiguous().numpy().astype("<f4")
    return (name, "F32", a.shape, a.tobytes())


def make(variant, out):
    channels, side, multiplier, hidden, mean, std, seed = VARIANTS[variant]
    torch.manual_seed(seed)
    net = Siamese(channels, multiplier, hidden)
    rng = np.random.default_rng(seed)
    current = rng.integers(0, 256, size=(BATCH, side, side, channels), dtype=np.uint8)
    target = rng.integers(0, 256, size=(1, side, side, channels), dtype=np.uint8)
    labels = torch.from_numpy(rng.uniform(0, 1, size=(BATCH, 4)).astype(np.float32))

    x_cur = to_input(current, mean, std)
    x_tgt = to_input(target, mean, std).expand(BATCH, -1, -1, -1)
    output = net(x_cur, x_tgt)
    loss = nn.MSELoss()(output, labels)
    net.zero_grad()
    loss.backward()
    names = [n for n, _ in net.named_parameters()]
    params = dict(net.named_parameters())
    fp32_grads = {n: params[n].grad.clone() for n in names}
    # The same step under bf16 autocast (its products in bf16, float32 master weights).
    net.zero_grad()
    with torch.autocast("cpu", dtype=torch.bfloat16):
        autocast_output = net(x_cur, x_tgt)
    nn.MSELoss()(autocast_output.float(), labels).backward()
    bf16_grads = {n: params[n].grad.clone() for n in names}
    for n in names:
        params[n].grad = fp32_grads[n]

    sgd_net = Siamese(channels, multiplier, hidden)
    sgd_net.load_state_dict(net.state_dict())
    adam_net = Siamese(channels, multiplier, hidden)
    adam_net.load_state_dict(net.state_dict())
    for copy, optimiser in ((sgd_net, torch.optim.SGD(sgd_net.parameters(), lr=SGD_LR)),
                            (adam_net, torch.optim.Adam(adam_net.parameters(), lr=ADAM_LR))):
        for n, p in copy.named_parameters():
            p.grad = params[n].grad.clone()
        optimiser.step()

    write_safetensors(os.path.join(out, f"torch_model_{variant}.safetensors"),
                      [f32(n, t) for n, t in net.state_dict().items()])
    tensors = [("current", "BF16", current.shape, bf16_bytes(current)),
               ("target", "BF16", target.shape, bf16_bytes(target)),
               f32("labels", labels), f32("output", output), f32("loss", loss.reshape(1))]
    tensors += [f32("grad." + n, params[n].grad) for n in names]
    tensors += [f32("bf16grad." + n, bf16_grads[n]) for n in names]
    tensors += [f32("sgd." + n, p) for n, p in sgd_net.named_parameters()]
    tensors += [f32("adam." + n, p) for n, p in adam_net.named_parameters()]
    metadata = {"input_mean": json.dumps(mean), "input_std": json.dumps(std),
                "input_size": str(side), "sgd_lr": repr(SGD_LR), "adam_lr": repr(ADAM_LR),
                "torch_version": torch.__version__}
    write_safetensors(os.path.join(out, f"golden_{variant}.safetensors"), tensors, metadata)

    def png(name, image_hwc):
        bgr = image_hwc if channels == 1 else cv2.cvtColor(image_hwc, cv2.COLOR_RGB2BGR)
        assert cv2.imwrite(os.path.join(out, name), bgr)
    png(f"{variant}_current0.png", current[0])
    png(f"{variant}_target.png", target[0])
    print(f"{variant}: {sum(p.numel() for p in net.parameters())} parameters, output[0] "
          f"{output[0].tolist()}, loss {loss.item():.6g}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser.add_argument("--out", default=os.path.join(root, "tests", "nn", "golden"))
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    torch.set_num_threads(1)
    for variant in VARIANTS:
        make(variant, args.out)


if __name__ == "__main__":
    main()
