"""seegrasp: learned image-based visual servoing for grasping, from Python (docs/python.md).

    import seegrasp
    controller = seegrasp.Controller.load("run/model.safetensors")
    command = controller.tick(seegrasp.Observation.from_mask(mask), dt=0.04)

The controller, the model and the ONNX export live in the extension ``seegrasp._seegrasp``
(which links the controller's libraries only); ``seegrasp.dataset`` (HDF5) and the pipeline
functions generate/train/evaluate (the simulator, the trainer) load their own extensions when
first used.
"""

import importlib as _importlib

from ._errors import ConfigError, Error, FileError, FormatError
from ._seegrasp import *  # noqa: F401,F403  (the names are listed in _seegrasp.__all__)
from ._seegrasp import __version__
from ._pipeline_api import command_line, evaluate, generate, train


def __getattr__(name):
    # seegrasp.dataset without an explicit import, loaded on first use (it loads HDF5).
    if name == "dataset":
        return _importlib.import_module(".dataset", __name__)
    raise AttributeError(f"module 'seegrasp' has no attribute '{name}'")
