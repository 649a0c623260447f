"""seegrasp.dataset: the C++ reader's arrays, checked against h5py reading the same file, without
copies where the layout allows, and the reader's refusals with the reader's messages."""

import gc

import h5py
import numpy as np
import pytest

import seegrasp
from conftest import cli_error, small_dataset  # noqa: F401  (a fixture)


STATES = ("joint_positions", "tcp_pose", "camera_pose", "ball_position", "command", "time")


def read_with_h5py(path):
    """Everything of the file, by h5py (closed before seegrasp opens it: one process may not
    hold an HDF5 file open through two libraries' settings at once)."""
    with h5py.File(path, "r") as f:
        out = {"total": f["data"].attrs["total"], "action_min": f["data"].attrs["action_min"],
               "demos": {}}
        for key in f["data"].keys():
            g = f["data"][key]
            out["demos"][int(key.split("_")[1])] = {
                "images": g["obs/current_image"][()], "actions": g["actions"][()],
                "target": g["target_image"][()], "num_samples": g.attrs["num_samples"],
                **{name: g["states/" + name][()] for name in STATES}}
        return out


def test_images_labels_targets_and_states_are_what_h5py_reads(small_dataset):
    expected = read_with_h5py(small_dataset)
    ds = seegrasp.dataset.open(small_dataset)
    assert ds.total_samples == expected["total"]
    assert ds.demos == sorted(expected["demos"])
    for demo, e in expected["demos"].items():
        np.testing.assert_array_equal(ds.images(demo), e["images"])
        np.testing.assert_array_equal(ds.images(demo, 2, 5), e["images"][2:5])
        np.testing.assert_array_equal(ds.actions(demo), e["actions"])
        np.testing.assert_array_equal(ds.target_image(demo), e["target"])
        states = ds.states(demo)
        for name in STATES:
            np.testing.assert_array_equal(states[name], e[name])
        assert ds.demo_info(demo)["num_samples"] == e["num_samples"]
    np.testing.assert_array_equal(ds.action_min, expected["action_min"])
    assert ds.image_shape == (64, 64, 1)
    assert ds.env_args["image"]["size_px"] == 64


def test_labels_are_read_only_views_of_the_readers_memory(small_dataset):
    ds = seegrasp.dataset.open(small_dataset)
    a, b = ds.actions(0), ds.actions(0)
    assert np.shares_memory(a, b) and not a.flags.writeable
    with pytest.raises(ValueError):
        a[0, 0] = 0.5
    expected = a.copy()
    ds.close()
    del ds
    gc.collect()
    np.testing.assert_array_equal(a, expected)  # the view keeps the reader's memory


def test_images_are_read_into_the_callers_array(small_dataset):
    ds = seegrasp.dataset.open(small_dataset)
    n = ds.demo_info(0)["num_samples"]
    out = np.zeros((n, 64, 64, 1), np.uint8)
    assert ds.images(0, out=out) is out
    np.testing.assert_array_equal(out, ds.images(0))
    with pytest.raises(seegrasp.ConfigError, match="out: expected"):
        ds.images(0, out=np.zeros((n, 64, 64), np.uint8))
    with pytest.raises(seegrasp.ConfigError, match="0 <= start <= stop"):
        ds.images(0, 0, n + 1)


def test_samples_of_a_split_read_in_one_call(small_dataset):
    ds = seegrasp.dataset.open(small_dataset)
    refs = ds.samples("train")
    assert refs.shape[1] == 2
    assert sorted(set(refs[:, 0])) == sorted(ds.split("train"))
    images, actions = ds.read_samples(refs[:7])
    for k, (demo, index) in enumerate(refs[:7]):
        np.testing.assert_array_equal(images[k], ds.images(demo, index, index + 1)[0])
        np.testing.assert_array_equal(actions[k], ds.actions(demo)[index])
    with pytest.raises(seegrasp.ConfigError):
        ds.samples("test")


def test_a_truncated_file_is_refused_with_the_readers_message(small_dataset, tmp_path):
    cut = tmp_path / "cut.h5"
    data = small_dataset.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(seegrasp.FormatError) as caught:
        seegrasp.dataset.open(cut)
    assert str(caught.value) == cli_error("inspect", cut)
    with pytest.raises(seegrasp.FileError):
        seegrasp.dataset.open(tmp_path / "none.h5")


def test_a_closed_dataset_says_so(small_dataset):
    with seegrasp.dataset.open(small_dataset) as ds:
        ds.actions(0)
    with pytest.raises(seegrasp.ConfigError, match="closed"):
        ds.images(0)


def test_reader_options_are_the_cpp_limits(small_dataset):
    options = seegrasp.dataset.ReaderOptions(max_image_side=32)
    assert options.isolate and options.cache_bytes == 32 << 20 and options.checker == ""
    assert seegrasp.dataset.ReaderOptions(**options.to_dict()) == options
    with pytest.raises(seegrasp.FormatError, match="32"):
        seegrasp.dataset.open(small_dataset, options)
    with pytest.raises(seegrasp.FormatError, match="32"):
        seegrasp.dataset.open(small_dataset, max_image_side=32, isolate=False)
    with pytest.raises(seegrasp.ConfigError) as caught:
        seegrasp.dataset.ReaderOptions(open_datasets=0).validate()
    assert str(caught.value).startswith("ReaderOptions.open_datasets = 0: expected")
    assert seegrasp.dataset.open(small_dataset, cache_bytes=0).total_samples > 0
