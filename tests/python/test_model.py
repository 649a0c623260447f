"""seegrasp.Model: files, the network on numpy images (as `seegrasp predict` computes it), the
weights as zero-copy views, the setup and label ranges as dicts."""

import gc
import json

import cv2
import numpy as np
import pytest

import seegrasp
from conftest import paper_shaped, random_images, run_cli


@pytest.fixture
def quick():
    model = seegrasp.Model.random("quick", seed=5)
    model.label_normalization = {"action_min": [-0.3, -0.3, -0.3, 0.0],
                                 "action_max": [0.3, 0.3, 0.3, 1.0]}
    return model


def test_save_and_load_keep_the_weights_and_metadata(tmp_path, quick):
    quick.setup = {"gripper_max_width": 0.08, "camera_fov_deg_min": 60, "camera_fov_deg_max": 80}
    quick.save(tmp_path / "m.safetensors")
    loaded = seegrasp.Model.load(tmp_path / "m.safetensors")
    assert loaded.metadata == quick.metadata
    assert loaded.setup["gripper_max_width"] == 0.08
    assert loaded.setup["camera_fov_deg_max"] == 80
    for name, tensor in quick.weights().items():
        np.testing.assert_array_equal(loaded.weights()[name], tensor)


def test_predict_is_what_the_cli_predicts_from_the_same_pixels(tmp_path):
    for model, channels in ((seegrasp.Model.random("quick", seed=2), 1), (paper_shaped(3), 3)):
        side = model.architecture["input_size"]
        current, target = random_images(2, side, channels, seed=channels)
        model.save(tmp_path / "m.safetensors")
        # PNG files hold BGR for OpenCV's codecs, which `seegrasp predict` reads them with.
        for name, image in (("c.png", current), ("t.png", target)):
            cv2.imwrite(str(tmp_path / name), image if channels == 1 else image[..., ::-1])
        printed = json.loads(run_cli("predict", "--model", tmp_path / "m.safetensors",
                                     "--current", tmp_path / "c.png",
                                     "--target", tmp_path / "t.png").stdout)
        raw = model.predict(current, target)
        assert raw.dtype == np.float32 and raw.shape == (4,)
        np.testing.assert_array_equal(raw, np.array(printed["raw"], dtype=np.float32))


def test_bgr_strided_and_single_channel_layouts_give_the_same_output():
    model = paper_shaped(4)
    current, target = random_images(2, 224, 3, seed=9)
    expected = model.predict(current, target)
    bgr = (current[..., ::-1], target[..., ::-1])
    np.testing.assert_array_equal(model.predict(*bgr, channels="bgr"), expected)
    # A crop out of a larger frame (row stride > width * channels) and a column-reversed view.
    frame = np.zeros((300, 320, 3), np.uint8)
    frame[10:234, 20:244] = current
    np.testing.assert_array_equal(model.predict(frame[10:234, 20:244], target), expected)
    flipped = np.ascontiguousarray(current[:, ::-1])
    np.testing.assert_array_equal(model.predict(flipped[:, ::-1], target), expected)
    gray = seegrasp.Model.random("quick", seed=1)
    g = random_images(1, 96, 1, seed=3)[0]
    np.testing.assert_array_equal(gray.predict(g[..., None], g), gray.predict(g, g))


def test_images_of_another_type_or_size_are_refused_naming_the_image():
    model = seegrasp.Model.random("quick", seed=1)
    image = random_images(1, 96, 1)[0]
    with pytest.raises(seegrasp.ConfigError) as caught:
        model.predict(image.astype(np.float64), image)
    assert str(caught.value) == "current image has dtype float64: expected uint8 (8-bit pixels)"
    with pytest.raises(seegrasp.ConfigError, match="target image") as caught:
        model.predict(image, image[:64, :64])
    assert "expected 96x96" in str(caught.value)
    with pytest.raises(seegrasp.ConfigError, match=r"shape \(96, 96, 2\)"):
        model.predict(np.zeros((96, 96, 2), np.uint8), image)
    with pytest.raises(seegrasp.ConfigError, match="channels"):
        model.predict(image, image, channels="rbg")


def test_weights_are_read_only_views_of_the_models_memory(quick):
    a = quick.weights()["features.0.weight"]
    b = quick.weights()["features.0.weight"]
    assert a.shape == (16, 1, 11, 11) and a.dtype == np.float32
    assert np.shares_memory(a, b)
    assert not a.flags.writeable
    with pytest.raises(ValueError):
        a[0, 0, 0, 0] = 1.0
    model = seegrasp.Model.random("quick", seed=8)
    head = model.weights()["head.5.weight"]
    expected = head.copy()
    del model  # the views keep the model's memory alive
    gc.collect()
    np.testing.assert_array_equal(head, expected)


def test_setup_and_label_ranges_are_checked_as_in_cpp(quick):
    with pytest.raises(seegrasp.ConfigError) as caught:
        quick.setup = {"gripper_max_width": -1.0}
    assert str(caught.value).startswith("ModelSetup.gripper_max_width = -1: expected")
    with pytest.raises(seegrasp.ConfigError, match="unknown field \"max_width\""):
        quick.setup = {"max_width": 0.08}
    with pytest.raises(seegrasp.ConfigError):
        quick.label_normalization = {"action_min": [0, 0, 0, 1], "action_max": [1, 1, 1, 1]}
    quick.setup = None
    assert quick.setup is None and "gripper_max_width" not in quick.metadata


def test_to_physical_uses_the_models_label_ranges(quick):
    physical = quick.to_physical(np.array([0.0, 0.5, 1.0, 0.25], np.float32))
    np.testing.assert_allclose(physical, [-0.3, 0.0, 0.3, 0.25])
    with pytest.raises(seegrasp.ConfigError, match="no label normalisation"):
        seegrasp.Model.random("quick").to_physical(np.zeros(4))


def write_safetensors(path, tensors, metadata):
    """A safetensors file by its spec: 8-byte little-endian header length, the JSON header
    (tensors' dtype, shape, data_offsets, and __metadata__), then the data."""
    header, blobs, offset = {"__metadata__": metadata}, [], 0
    for name, array in tensors.items():
        data = np.ascontiguousarray(array, dtype=np.float32).tobytes()
        header[name] = {"dtype": "F32", "shape": list(array.shape),
                        "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    text = json.dumps(header).encode()
    with open(path, "wb") as f:
        f.write(len(text).to_bytes(8, "little") + text + b"".join(blobs))


def test_a_model_that_turns_the_hand_gives_five_outputs_and_its_yaw_in_rad_s(tmp_path, quick):
    weights = {name: np.array(t) for name, t in quick.weights().items()}
    last = max(int(n.split(".")[1]) for n in weights if n.startswith("head."))
    rng = np.random.default_rng(3)
    w, b = weights[f"head.{last}.weight"], weights[f"head.{last}.bias"]
    weights[f"head.{last}.weight"] = np.vstack([w, rng.uniform(-0.1, 0.1, (1, w.shape[1]))])
    weights[f"head.{last}.bias"] = np.append(b, 0.05)
    metadata = dict(quick.metadata, outputs="vx,vy,vz,width,yaw_rate", yaw_rate_limit="0.8")
    write_safetensors(tmp_path / "yaw.safetensors", weights, metadata)
    model = seegrasp.Model.load(tmp_path / "yaw.safetensors")  # warns: no tensor checksums
    side = model.architecture["input_size"]
    current, target = random_images(2, side, 1, seed=9)
    raw = model.predict(current, target)
    assert raw.shape == (5,)
    # The first four are the four-output network's: the fifth row adds an output, nothing else.
    np.testing.assert_array_equal(raw[:4], quick.predict(current, target))
    physical = model.to_physical(raw)
    assert physical.shape == (5,)
    assert physical[4] == pytest.approx((2 * float(raw[4]) - 1) * 0.8, rel=1e-6)
    with pytest.raises(seegrasp.ConfigError, match="expected the network's 5"):
        model.to_physical(raw[:4])
    # Without yaw_rate_limit the output set is refused, naming the key.
    del metadata["yaw_rate_limit"]
    write_safetensors(tmp_path / "bad.safetensors", weights, metadata)
    with pytest.raises(seegrasp.FormatError, match="yaw_rate_limit"):
        seegrasp.Model.load(tmp_path / "bad.safetensors")
