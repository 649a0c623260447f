"""The ONNX export: onnx.checker accepts it and OpenCV's dnn module computes what seegrasp's
forward pass computes (the quick preset and a small model of the paper's geometry; the full
paper preset is test_onnx_paper.py)."""

import cv2
import numpy as np
import onnx
import pytest

import seegrasp
from conftest import paper_shaped, random_images, run_cli

TOLERANCE = 1e-5


def normalised(images, model):
    """The graph's input: NCHW float32, x = (pixel / 255 - mean[c]) / std[c]."""
    norm = model.input_normalization
    x = images.astype(np.float32) / 255.0
    if x.ndim == 3:
        x = x[..., None]
    x = (x - np.array(norm["mean"], np.float32)) / np.array(norm["std"], np.float32)
    return np.ascontiguousarray(x.transpose(0, 3, 1, 2))


def max_parity_error(model, path, pairs=3, seed=0):
    """Runs the file with OpenCV's dnn on a batch of pairs; the largest difference from
    Model.predict over every output."""
    side = model.architecture["input_size"]
    channels = 1 if model.architecture["pixel_format"] == "gray" else 3
    current = random_images(pairs, side, channels, seed=seed)
    target = random_images(pairs, side, channels, seed=seed + 1)
    net = cv2.dnn.readNetFromONNX(str(path))
    net.setInput(normalised(current, model), "current")
    net.setInput(normalised(target, model), "target")
    out = net.forward()
    assert out.shape == (pairs, 4)
    ours = np.stack([model.predict(c, t) for c, t in zip(current, target)])
    return float(np.abs(out - ours).max())


@pytest.mark.parametrize("preset", ["quick", "paper_shaped"])
def test_the_checker_passes_and_opencv_matches_our_forward_pass(tmp_path, preset):
    model = seegrasp.Model.random("quick", seed=11) if preset == "quick" else paper_shaped(12)
    path = tmp_path / "m.onnx"
    model.export_onnx(path)
    onnx.checker.check_model(str(path), full_check=True)
    error = max_parity_error(model, path)
    print(f"ONNX parity {preset}: max abs error {error:.3g}")
    assert error <= TOLERANCE


def test_a_non_identity_input_normalisation_is_the_documented_formula(tmp_path):
    # As an ImageNet-initialised model records it.
    model = paper_shaped(13)
    model.input_normalization = {"mean": [0.485, 0.456, 0.406], "std": [0.229, 0.224, 0.225]}
    model.export_onnx(tmp_path / "n.onnx")
    assert max_parity_error(model, tmp_path / "n.onnx") <= TOLERANCE


def test_the_metadata_holds_the_model_files_keys_and_the_layout(tmp_path):
    model = seegrasp.Model.random("quick", seed=2)
    model.setup = {"gripper_max_width": 0.08}
    model.label_normalization = {"action_min": [-1, -1, -1, 0], "action_max": [1, 1, 1, 1]}
    model.export_onnx(tmp_path / "m.onnx", seegrasp.OnnxExportOptions(batch=2), opset=17)
    proto = onnx.load(str(tmp_path / "m.onnx"))
    assert proto.graph.input[0].type.tensor_type.shape.dim[0].dim_value == 2
    props = {p.key: p.value for p in proto.metadata_props}
    for key, value in model.metadata.items():
        assert props[key] == value, key
    assert props["onnx_input_layout"].startswith("NCHW float32 [batch, 1, 96, 96]")
    assert "pixel / 255" in props["onnx_input_normalization"]
    assert proto.opset_import[0].version == 17
    assert [i.name for i in proto.graph.input] == ["current", "target"]
    assert [o.name for o in proto.graph.output] == ["raw"]


def test_the_cli_writes_the_same_file(tmp_path):
    model = seegrasp.Model.random("quick", seed=4)
    model.save(tmp_path / "m.safetensors")
    run_cli("export", "--model", tmp_path / "m.safetensors", "--onnx", tmp_path / "cli.onnx")
    loaded = seegrasp.Model.load(tmp_path / "m.safetensors")
    assert (tmp_path / "cli.onnx").read_bytes() == loaded.onnx_bytes()


def test_bad_options_are_refused_before_writing(tmp_path):
    model = seegrasp.Model.random("quick")
    with pytest.raises(seegrasp.ConfigError) as caught:
        model.export_onnx(tmp_path / "m.onnx", opset=12)
    assert str(caught.value) == "OnnxExportOptions.opset = 12: expected an integer in [13, 17]"
    assert not (tmp_path / "m.onnx").exists()
    with pytest.raises(seegrasp.FileError):
        model.export_onnx(tmp_path / "missing" / "m.onnx")
