"""seegrasp.dataset: a seegrasp dataset (HDF5, docs/dataset.md) as numpy arrays.

    ds = seegrasp.dataset.open("D.h5")
    images = ds.images(0)            # (N, H, W, C) uint8, decompressed straight into the array
    labels = ds.actions(0)           # (N, 4) float32, a read-only view of the reader's memory

The file is read by the C++ reader with every check it makes (docs/security.md): a truncated or
corrupt file raises seegrasp.FormatError with the reader's message.
"""

import json as _json

from ._dataset import Dataset, ReaderOptions
from ._dataset import open_with as _open_with

__all__ = ["Dataset", "ReaderOptions", "open"]


def open(path, options=None, **fields):  # noqa: A001  (the module's verb, as in io.open)
    """Opens and checks the dataset at ``path``; see Dataset for what it reads.

    options: a ReaderOptions; keyword arguments set its fields (``isolate=False``,
    ``cache_bytes=0``). Raises seegrasp.FileError or seegrasp.FormatError with the reader's message.
    """
    options = ReaderOptions() if options is None else options
    if fields:
        options = options.replace(**fields)
    return _open_with(path, options)


def _env_args(self):
    """The generator's configuration (the file's env_args) as a dict."""
    return _json.loads(self.env_args_json)


def _enter(self):
    return self


def _exit(self, *exc):
    self.close()
    return False


Dataset.env_args = property(_env_args)
Dataset.__enter__ = _enter
Dataset.__exit__ = _exit
