"""seegrasp.dataset: a seegrasp dataset (HDF5, docs/dataset.md) as numpy arrays."""

import os
from typing import Any

import numpy as np
import numpy.typing as npt

class Dataset:
    """An open dataset, read by the C++ reader with all of its checks (docs/security.md).

    Reading releases the GIL; the methods may be called from several threads at once.
    """

    @property
    def name(self) -> str:
        """The path it was opened as."""
    @property
    def image_shape(self) -> tuple[int, int, int]:
        """(H, W, C) of every image: C = 1 (gray) or 3 (RGB)."""
    @property
    def total_samples(self) -> int: ...
    @property
    def demos(self) -> list[int]:
        """The demonstrations' indices i (groups /data/demo_<i>), in order."""
    @property
    def action_names(self) -> list[str]: ...
    @property
    def action_min(self) -> list[float]:
        """Label ranges: value = min + label * (max - min); vx, vy, vz m/s (camera frame), width."""
    @property
    def action_max(self) -> list[float]: ...
    @property
    def env_args_json(self) -> str:
        """The generator's configuration, verbatim."""
    @property
    def env_args(self) -> dict[str, Any]:
        """The generator's configuration as a dict."""
    @property
    def split_names(self) -> list[str]: ...
    def split(self, name: str) -> list[int]:
        """The demonstrations of mask/<name> ("train", "valid"), in the file's order."""
    def demo_info(self, demo: int) -> dict[str, Any]:
        """{demo, name, num_samples, ball_radius (m)}."""
    def actions(self, demo: int) -> npt.NDArray[np.float32]:
        """(N, 4) normalised labels [vx, vy, vz, width] in [0, 1]: a read-only view of the
        reader's memory (no copy; it keeps the reader's memory alive)."""
    def images(self, demo: int, start: int = 0, stop: int | None = None, *,
               out: npt.NDArray[np.uint8] | None = None) -> npt.NDArray[np.uint8]:
        """Samples [start, stop) of ``demo`` as (n, H, W, C) uint8, decompressed straight into the
        returned array (``out`` when given: C-contiguous, that shape; it is returned)."""
    def target_image(self, demo: int, *,
                     out: npt.NDArray[np.uint8] | None = None) -> npt.NDArray[np.uint8]:
        """(H, W, C) uint8."""
    def states(self, demo: int) -> dict[str, npt.NDArray[np.float64]]:
        """joint_positions (N, 7) rad, tcp_pose and camera_pose (N, 7) base frame [x, y, z, qx,
        qy, qz, qw], ball_position (N, 3) m, command (N, 4), time (N,) s; the reader's arrays
        handed over without a copy."""
    def samples(self, split: str) -> npt.NDArray[np.uint32]:
        """The (M, 2) [demo, index] rows of a split, in the order the trainer's --no-shuffle
        reads them."""
    def read_samples(self, samples: npt.ArrayLike, *, images: bool = True,
                     actions: bool = True) -> tuple[npt.NDArray[np.uint8] | None,
                                                    npt.NDArray[np.float32] | None]:
        """Images (M, H, W, C) and labels (M, 4) of (M, 2) [demo, index] rows."""
    def storage_summary(self) -> str: ...
    def close(self) -> None:
        """Lets the reader go (arrays already returned stay valid)."""
    def __enter__(self) -> "Dataset": ...
    def __exit__(self, *exc: object) -> bool: ...

class ReaderOptions:
    """How the reader opens a file and the limits it checks before allocating
    (dataset/reader.hpp); keyword construction, repr, validate()."""

    cache_bytes: int
    open_datasets: int
    max_image_side: int
    max_samples_per_demo: int
    max_demos: int
    max_chunk_bytes: int
    max_attribute_bytes: int
    isolate: bool
    isolation_timeout_s: float
    checker: str
    def __init__(self, *, cache_bytes: int = 33554432, open_datasets: int = 64,
                 max_image_side: int = 4096, max_samples_per_demo: int = 16777216,
                 max_demos: int = 16777216, max_chunk_bytes: int = 67108864,
                 max_attribute_bytes: int = 16777216, isolate: bool = True,
                 isolation_timeout_s: float = 120.0,
                 checker: str | os.PathLike[str] = "") -> None: ...
    def validate(self) -> None: ...
    def replace(self, **changes: Any) -> ReaderOptions: ...
    def to_dict(self) -> dict[str, Any]: ...

def open(path: str | os.PathLike[str], options: ReaderOptions | None = None,
         **fields: Any) -> Dataset:
    """Opens and checks the dataset; keyword arguments set the options' fields
    (isolate=False). Raises seegrasp.FileError (cannot read) or seegrasp.FormatError (not a
    valid seegrasp dataset), with the reader's message."""
