#!/usr/bin/python3
"""Writes the hostile inputs of tests/cli/hostile_inputs_test.cpp from valid ones.

  make_hostile_inputs.py --dataset GOOD.h5 --model GOOD.safetensors --photo PHOTO.jpg --out DIR

Each class is a file (or a FIFO) a user did not make: datasets whose data are not in the file
(virtual datasets, external links, soft and hard links), values nested far deeper than any file of
ours, non-finite states, models whose bytes or bounds changed, metadata that would write megabytes
or terminal codes into a message, image headers that claim 20000 x 20000 pixels, truncated images.
DIR/manifest.json lists the classes: for each, the seegrasp command lines to run on it ("{cli}"
stands for nothing: the test puts the binary first; "{dir}" is DIR) and a fragment the refusal
must contain. Needs numpy and h5py (Debian's python3-numpy, python3-h5py under /usr/bin/python3).
Generated on each run, never committed (docs/security.md).
"""
import argparse
import json
import os
import shutil
import struct
import zlib

import h5py
import numpy as np

DEEP = 100_000  # levels: 10^5 crashed inspect and train before the reader bounded the depth


def copy(src, dst):
    shutil.copyfile(src, dst)
    return dst


def deep_json(key, depth=DEEP):
    return "{\"%s\": %s1%s}" % (key, "[" * depth, "]" * depth)


def set_env_args(path, text):
    with h5py.File(path, "r+") as f:
        f["data"].attrs["env_args"] = np.bytes_(text.encode())


def replace_with(path, name, make):
    """Deletes `name` and lets `make(file)` put something else there."""
    with h5py.File(path, "r+") as f:
        del f[name]
        make(f)


def virtual_onto(path, name, source_file, source_name):
    with h5py.File(path, "r+") as f:
        old = f[name]
        shape, dtype = old.shape, old.dtype
        del f[name]
        layout = h5py.VirtualLayout(shape=shape, dtype=dtype)
        layout[...] = h5py.VirtualSource(source_file, source_name, shape=shape)
        f.create_virtual_dataset(name, layout, fillvalue=0.25 if dtype.kind == "f" else 0)


def edit_dataset(path, name, change):
    with h5py.File(path, "r+") as f:
        data = f[name][...]
        f[name][...] = change(data)


# ------------------------------------------------------------------------------ safetensors


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    return json.loads(data[8:8 + n]), data[8 + n:]


def write_safetensors(path, header, buffer):
    text = json.dumps(header, separators=(",", ":"), ensure_ascii=False).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + buffer)


def model_with_metadata(good, path, change):
    header, buffer = read_safetensors(good)
    change(header["__metadata__"])
    write_safetensors(path, header, buffer)


def model_with_byte_changed(good, path):
    header, buffer = read_safetensors(good)
    info = header["head.1.weight"]
    buffer = bytearray(buffer)
    buffer[info["data_offsets"][0] + 5] ^= 0x40
    write_safetensors(path, header, bytes(buffer))


def model_with_long_name(good, path, length):
    header, buffer = read_safetensors(good)
    header["x" * length] = {"dtype": "F32", "shape": [0], "data_offsets": [len(buffer)] * 2}
    write_safetensors(path, header, buffer)


# ----------------------------------------------------------------------------------- images


def png_chunk(kind, payload):
    return (struct.pack(">I", len(payload)) + kind + payload +
            struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF))


def png_claiming(width, height):
    """A well-formed PNG whose header claims width x height gray pixels, with one compressed
    row of data (what a decompression bomb looks like up to the point a careful reader stops)."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(b"\0" * (width + 1))
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", idat) +
            png_chunk(b"IEND", b""))


def jpeg_claiming(jpeg, width, height):
    data = bytearray(jpeg)
    i = 2
    while i + 9 < len(data):
        marker, length = data[i + 1], (data[i + 2] << 8) | data[i + 3]
        if 0xC0 <= marker <= 0xC2:
            data[i + 5:i + 9] = struct.pack(">HH", height, width)
            return bytes(data)
        i += 2 + length
    raise SystemExit("no start-of-frame segment in the photo")


# ------------------------------------------------------------------------------------ cases


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--model", required=True)
    parser.add_argument("--photo", required=True)
    parser.add_argument("--out", required=True)
    a = parser.parse_args()
    d = a.out
    os.makedirs(d, exist_ok=True)
    cases = []

    def dataset_case(name, cls, fragment, make, commands=("inspect", "train")):
        path = os.path.join(d, name + ".h5")
        if os.path.lexists(path):
            os.remove(path)
        make(path)
        runs = []
        if "inspect" in commands:
            runs.append(["inspect", path])
        if "train" in commands:
            runs.append(["train", "--dataset", path, "--out", os.path.join(d, "run-" + name),
                         "--preset", "quick", "--steps", "1", "--threads", "1"])
        cases.append({"class": cls, "name": name, "names": fragment, "runs": runs})

    good = a.dataset
    other = copy(good, os.path.join(d, "other.h5"))

    # Nesting.
    for key in ("seed", "gripper_max_width_m", "fov_range_deg", "per_camera_target"):
        dataset_case("deep_" + key, "signal", "JSON nested more than 64 levels deep",
                     lambda p, k=key: set_env_args(copy(good, p), deep_json(k)))

    # Non-regular files.
    fifo_h5 = os.path.join(d, "fifo.h5")
    fifo_model = os.path.join(d, "fifo.safetensors")
    for p in (fifo_h5, fifo_model):
        if os.path.lexists(p):
            os.remove(p)
        os.mkfifo(p)
    cases.append({"class": "hang", "name": "fifo_dataset", "names": "is a FIFO",
                  "runs": [["inspect", fifo_h5],
                           ["train", "--dataset", fifo_h5, "--out", os.path.join(d, "run-fifo"),
                            "--preset", "quick", "--steps", "1"]]})
    cases.append({"class": "hang", "name": "fifo_model", "names": "is a FIFO",
                  "runs": [["inspect", fifo_model],
                           ["predict", "--model", fifo_model, "--current", a.photo,
                            "--target", a.photo],
                           ["train", "--dataset", good, "--out", os.path.join(d, "run-fifo-init"),
                            "--preset", "quick", "--steps", "1", "--init", fifo_model]]})
    dataset_case("external_link_to_fifo", "hang", "is an external link to",
                 lambda p: replace_with(copy(good, p), "data/demo_1/actions",
                                        lambda f: f.__setitem__("data/demo_1/actions",
                                                                h5py.ExternalLink(fifo_h5, "/x"))))

    # Silent substitution.
    dataset_case("virtual_labels_missing_file", "substitution", "is a virtual dataset",
                 lambda p: virtual_onto(copy(good, p), "data/demo_0/actions",
                                        os.path.join(d, "missing.h5"), "/labels"))
    dataset_case("virtual_images_missing_file", "substitution", "is a virtual dataset",
                 lambda p: virtual_onto(copy(good, p), "data/demo_0/obs/current_image",
                                        os.path.join(d, "missing.h5"), "/images"))
    dataset_case("virtual_labels_other_file", "substitution", "is a virtual dataset",
                 lambda p: virtual_onto(copy(good, p), "data/demo_1/actions", other,
                                        "/data/demo_1/actions"))
    dataset_case("external_link_other_file", "substitution", "is an external link to",
                 lambda p: replace_with(copy(good, p), "data/demo_1/actions",
                                        lambda f: f.__setitem__(
                                            "data/demo_1/actions",
                                            h5py.ExternalLink(other, "/data/demo_1/actions"))))
    dataset_case("soft_link_demo", "substitution", "is a soft link to",
                 lambda p: replace_with(copy(good, p), "data/demo_2",
                                        lambda f: f.__setitem__("data/demo_2",
                                                                h5py.SoftLink("/data/demo_0"))))
    dataset_case("soft_link_labels", "substitution", "is a soft link to",
                 lambda p: replace_with(copy(good, p), "data/demo_1/actions",
                                        lambda f: f.__setitem__(
                                            "data/demo_1/actions",
                                            h5py.SoftLink("/data/demo_0/actions"))))
    dataset_case("hard_link_demo", "substitution", "names (hard links)",
                 lambda p: replace_with(copy(good, p), "data/demo_2",
                                        lambda f: f.__setitem__("data/demo_2", f["data/demo_0"])))
    dataset_case("nan_state", "substitution", "expected a finite number",
                 lambda p: edit_dataset(copy(good, p), "data/demo_1/states/tcp_pose",
                                        lambda x: np.where(np.arange(x.size).reshape(x.shape) == 9,
                                                           np.nan, x)))
    dataset_case("time_backwards", "substitution", "states/time decreases",
                 lambda p: edit_dataset(copy(good, p), "data/demo_1/states/time",
                                        lambda t: t[::-1].copy()))
    inverted = copy(good, os.path.join(d, "inverted.h5"))
    with h5py.File(inverted, "r+") as f:
        for demo in f["data"]:
            images = f["data"][demo]["obs/current_image"]
            images[...] = 255 - images[...]
    cases.append({"class": "substitution", "name": "resume_on_inverted_images",
                  "names": "other images or states", "resume_from": good, "dataset": inverted,
                  "runs": []})

    # Models.
    def model_case(name, cls, fragment, make, inspect_fragment=None):
        path = os.path.join(d, name + ".safetensors")
        make(path)
        cases.append({"class": cls, "name": name, "names": fragment,
                      "runs": [["inspect", path],
                               ["predict", "--model", path, "--current", a.photo, "--target",
                                a.photo]]})

    model_case("weight_byte_changed", "substitution", "its bytes have CRC-32C",
               lambda p: model_with_byte_changed(a.model, p))
    model_case("action_max_1e308", "substitution", "velocity bounds within +-10 m/s",
               lambda p: model_with_metadata(a.model, p, lambda m: m.update(
                   action_min="[-0.1,-0.1,-0.1,0]", action_max="[1e308,0.1,0.1,1]")))
    model_case("tensor_name_50mb", "resources", "xxxxxxxxxxxxxxxx...(52428800 bytes)",
               lambda p: model_with_long_name(a.model, p, 50 << 20))
    model_case("metadata_value_30mb", "resources", "metadata pixel_format",
               lambda p: model_with_metadata(a.model, p, lambda m: m.__setitem__(
                   "pixel_format", "g" * (30 << 20))))
    escape = os.path.join(d, "metadata_escape_codes.safetensors")
    model_with_metadata(a.model, escape, lambda m: m.__setitem__(
        "note", "\x1b]0;owned\x07\x1b[2J\x1b[31mred"))
    cases.append({"class": "messages", "name": "metadata_escape_codes", "names": "note",
                  "no_raw_escape": True, "runs": [["inspect", escape]], "succeeds": True})

    # Images.
    with open(a.photo, "rb") as f:
        jpeg = f.read()
    images = {
        "truncated.jpg": (jpeg[:len(jpeg) // 2], "the JPEG file is truncated"),
        "bomb.jpg": (jpeg_claiming(jpeg, 20000, 20000), "according to its header"),
        "bomb.png": (png_claiming(20000, 20000), "according to its header"),
    }
    for name, (data, fragment) in images.items():
        path = os.path.join(d, name)
        with open(path, "wb") as f:
            f.write(data)
        cases.append({"class": "resources" if "bomb" in name else "substitution",
                      "name": name, "names": fragment,
                      "runs": [["predict", "--model", a.model, "--current", path, "--target",
                                a.photo],
                               ["servo", "--model", a.model, "--image", path, "--pick-hsv",
                                "0,0,8,8"]]})

    # Paths and counts.
    directory = os.path.join(d, "a_directory")
    os.makedirs(directory, exist_ok=True)
    cases.append({"class": "paths", "name": "generate_pairs_negative",
                  "names": "expected a whole number", "usage": True,
                  "runs": [["generate", "--pairs", "-1", "--dataset", os.path.join(d, "n.h5")]]})
    cases.append({"class": "paths", "name": "generate_out_dev_full", "names": "a character device",
                  "runs": [["generate", "--pairs", "50", "--dataset", "/dev/full"]]})
    cases.append({"class": "paths", "name": "generate_out_directory", "names": "is a directory",
                  "runs": [["generate", "--pairs", "50", "--dataset", directory]]})

    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump(cases, f, indent=1)


if __name__ == "__main__":
    main()
