#!/usr/bin/python3
"""Exports the tiny YOLO-style ONNX detectors that tests/vision_dnn uses as fixtures.

The network is not trained: its weights are set by hand so that it finds saturated red and blue
patches, which makes the C++ test able to check the whole path (letterbox, decoding, score
threshold, NMS, class filter, box back in image pixels) against boxes it can predict.

  input   1x3x64x64, RGB in [0, 1] (what cv::dnn::blobFromImage(img, 1/255, swapRB) makes)
  cells   8x8, stride 8 px; each cell reports one box
  score   colourfulness of the cell's pixels: red = R - (G + B)/2, blue = B - (R + G)/2, as
          class scores; objectness also weighs the coloured fraction of the 3x3 neighbourhood
          (highest at a blob's centre cell)
  box     centred on the coloured pixels' centroid over the cell's 3x3 neighbourhood, side
          24 * sqrt(coloured fraction of that neighbourhood) px: a blob of up to 24 px gets the
          same box from every cell around it
  yolov5  output 1x64x7: cx, cy, w, h, objectness, red, blue (sigmoids applied, as YOLOv5 does)
  yolov8  output 1x6x64: cx, cy, w, h, red * fraction, blue * fraction (channel-major, no
          objectness, as YOLOv8 does)

Exported at opset 12 with static shapes and without Clip/min/chunk/uneven split: what OpenCV 4.6's
importer reads correctly. Beside each model it writes a reference input and torch's output for it
(raw float32, little endian) so the C++ test compares cv::dnn's numbers with torch's.

Usage: /usr/bin/python3 tools/make_onnx_fixture.py [OUT_DIR]   (default tests/vision_dnn/fixtures)
"""
import os
import sys

import numpy as np
import torch
from torch import nn

SIZE = 64
STRIDE = 8
CELLS = SIZE // STRIDE


class TinyYolo(nn.Module):
    def __init__(self, layout):
        super().__init__()
        self.layout = layout
        # Per-pixel colourfulness for the two classes.
        self.colour = nn.Conv2d(3, 2, 1, bias=False)
        with torch.no_grad():
            self.colour.weight[:] = torch.tensor(
                [[1.0, -0.5, -0.5], [-0.5, -0.5, 1.0]]).view(2, 3, 1, 1)
        self.cell = nn.AvgPool2d(STRIDE)
        self.around = nn.AvgPool2d(3, stride=1, padding=1, count_include_pad=True)
        # Each input pixel's centre (continuous input coordinates: pixel i spans [i, i + 1]).
        ys, xs = torch.meshgrid(torch.arange(SIZE), torch.arange(SIZE), indexing="ij")
        coords = torch.stack([xs + 0.5, ys + 0.5]).float()
        self.register_buffer("coords", coords.view(1, 2, SIZE, SIZE))

    def forward(self, x):
        c = torch.relu(self.colour(x))              # 1x2x64x64, >= 0
        per_cell = self.cell(c)                     # 1x2x8x8, mean colourfulness
        logits = 12.0 * (per_cell - 0.25)
        cls = torch.sigmoid(logits)                 # red, blue
        coloured = torch.sigmoid(40.0 * (c.sum(1, keepdim=True) - 0.3))  # 1x1x64x64 in (0,1)
        fraction = self.around(self.cell(coloured))  # 1x1x8x8
        side = 24.0 * torch.sqrt(fraction + 1e-6)
        # The box centre: the coloured pixels' centroid over the cell's 3x3 neighbourhood, so the
        # cells around a blob agree on its box (and NMS merges them).
        # (Every binary op with operands of one shape: OpenCV 4.6 mis-shapes broadcast Mul/Div.)
        weighted = self.around(self.cell(torch.cat([coloured, coloured], 1) * self.coords))
        centre = weighted / torch.cat([fraction, fraction], 1).add(1e-6)
        # Objectness peaks at the cell whose neighbourhood is most covered: a blob's centre.
        obj = fraction * torch.sigmoid(12.0 * (per_cell.sum(1, keepdim=True) - 0.25))
        box = torch.cat([centre, side, side], 1)  # 1x4x8x8
        if self.layout == "yolov5":
            out = torch.cat([box, obj, cls], 1).view(1, 7, CELLS * CELLS)
            return out.permute(0, 2, 1).contiguous()   # 1x64x7
        return torch.cat([box, cls * fraction], 1).view(1, 6, CELLS * CELLS)  # 1x6x64


def reference_input():
    """A 64x64 RGB image: a red square, a blue square, grey elsewhere, a little noise."""
    rng = np.random.default_rng(14)
    img = np.full((SIZE, SIZE, 3), 0.45, np.float32) + rng.normal(0, 0.02, (SIZE, SIZE, 3))
    img[8:32, 8:32] = (0.9, 0.1, 0.1)     # red, cells (1..3, 1..3)
    img[40:56, 32:56] = (0.1, 0.15, 0.9)  # blue
    return np.clip(img, 0, 1).transpose(2, 0, 1)[None].astype(np.float32)


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(__file__), "..", "tests", "vision_dnn", "fixtures")
    os.makedirs(out_dir, exist_ok=True)
    x = torch.from_numpy(reference_input())
    x.numpy().astype("<f4").tofile(os.path.join(out_dir, "tiny_input.f32"))
    for layout in ("yolov5", "yolov8"):
        model = TinyYolo(layout).eval()
        path = os.path.join(out_dir, f"tiny_{layout}.onnx")
        torch.onnx.export(model, x, path, opset_version=12, do_constant_folding=True,
                          input_names=["images"], output_names=["output"])
        with torch.no_grad():
            y = model(x).numpy()
        y.astype("<f4").tofile(os.path.join(out_dir, f"tiny_{layout}_output.f32"))
        print(f"{path}: output {list(y.shape)}")


if __name__ == "__main__":
    main()
