"""Shared helpers of the Python package's tests (run by ctest: tests/python/CMakeLists.txt).

The package comes from the build tree (PYTHONPATH=build/python); SEEGRASP_CLI is build/seegrasp,
which the tests run where they compare the package with the command line.
"""

import json
import os
import subprocess

import numpy as np
import pytest

import seegrasp

CLI = os.environ.get("SEEGRASP_CLI", "")


def run_cli(*args, check=True):
    """build/seegrasp with `args`; the CompletedProcess (text)."""
    if not CLI:
        pytest.fail("SEEGRASP_CLI is not set: run the tests through ctest")
    done = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and done.returncode != 0:
        pytest.fail(f"seegrasp {' '.join(map(str, args))} failed:\n{done.stderr}")
    return done


def cli_error(*args):
    """The message build/seegrasp prints for a failing command (after 'seegrasp: error: ')."""
    done = run_cli(*args, check=False)
    assert done.returncode == 1, done.stderr
    prefix = "seegrasp: error: "
    line = [l for l in done.stderr.splitlines() if l.startswith(prefix)][-1]
    return line[len(prefix):]


def random_images(count, side, channels, seed=0):
    shape = (count, side, side) if channels == 1 else (count, side, side, channels)
    return np.random.default_rng(seed).integers(0, 256, shape, dtype=np.uint8)


def paper_shaped(seed=0):
    """A small model of the paper's geometry: 224 px RGB (its last map is 6x6), narrow."""
    return seegrasp.Model.random("paper", seed=seed, width_multiplier=0.125, head_hidden=[32, 16])


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    """A few demonstrations of 64 px gray images, made with seegrasp.generate."""
    path = tmp_path_factory.mktemp("data") / "D.h5"
    seegrasp.generate(dataset=path, pairs=120, image_size=64, threads=2)
    return path


def read_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)
