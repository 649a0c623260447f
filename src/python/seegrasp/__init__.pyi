"""seegrasp: learned image-based visual servoing for grasping, from Python (docs/python.md)."""

import enum
import os
from typing import Any, Literal, Sequence

import numpy as np
import numpy.typing as npt

from . import dataset as dataset
from ._errors import ConfigError as ConfigError
from ._errors import Error as Error
from ._errors import FileError as FileError
from ._errors import FormatError as FormatError
from ._pipeline_api import command_line as command_line
from ._pipeline_api import evaluate as evaluate
from ._pipeline_api import generate as generate
from ._pipeline_api import train as train

__version__: str

PathLike = str | os.PathLike[str]
Image = npt.NDArray[np.uint8]
Channels = Literal["rgb", "bgr"]

class Model:
    """A seegrasp model: the Siamese AlexNet's architecture, weights and normalisations, and what
    it was trained for (its setup)."""

    @staticmethod
    def load(path: PathLike, *, input_size: int = 0) -> Model:
        """Reads a model file (safetensors). input_size: the side for a file that records none
        (a PyTorch state_dict). Raises FileError, FormatError naming the file and the tensor."""
    @staticmethod
    def random(preset: Literal["quick", "paper"] = "quick", *, seed: int = 0,
               input_size: int | None = None, pixel_format: Literal["gray", "rgb"] | None = None,
               width_multiplier: float | None = None, head_hidden: Sequence[int] | None = None,
               dropout: float | None = None) -> Model:
        """A freshly initialised model (PyTorch's initialisation, from seed) of a preset, with
        the given fields changed. Raises ConfigError naming a bad field."""
    def save(self, path: PathLike) -> None:
        """Writes the model atomically (float32, full metadata)."""
    @property
    def architecture(self) -> dict[str, Any]:
        """input_size, pixel_format, width_multiplier, head_hidden, dropout, branch_channels,
        parameters."""
    @property
    def input_normalization(self) -> dict[str, list[float]]:
        """{mean, std} per input channel: x = (pixel / 255 - mean) / std."""
    @input_normalization.setter
    def input_normalization(self, value: dict[str, Sequence[float]]) -> None: ...
    @property
    def label_normalization(self) -> dict[str, list[float]] | None:
        """{action_min, action_max}: physical = min + raw * (max - min) per output."""
    @label_normalization.setter
    def label_normalization(self, value: dict[str, Sequence[float]] | None) -> None: ...
    @property
    def setup(self) -> dict[str, Any] | None:
        """What the model was trained for: gripper_max_width (m), width_label, object_width,
        camera_fov_deg_min/max, target_radius_fraction, target_reference_fov_deg."""
    @setup.setter
    def setup(self, value: dict[str, Any] | None) -> None: ...
    @property
    def metadata(self) -> dict[str, str]:
        """The metadata the model file carries."""
    def weights(self) -> dict[str, npt.NDArray[np.float32]]:
        """Every tensor (features.0.weight, ..., head.5.bias) as a read-only view of the model's
        memory, in PyTorch's layout."""
    def predict(self, current: Image, target: Image, *, channels: Channels = "rgb",
                threads: int = 0) -> npt.NDArray[np.float32]:
        """The network on one image pair (both branches and the head): the 4 raw outputs
        [vx, vy, vz, width], and a fifth, the yaw rate's, for a model that turns the hand
        (Model.metadata["outputs"]). Images (S, S) or (S, S, C) uint8 at the model's input size and
        pixel format; channels says the order of 3-channel images. Releases the GIL."""
    def to_physical(self, raw: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Raw outputs -> [vx, vy, vz (m/s, camera frame), width] with the label ranges, and
        the yaw rate (rad/s about the optical axis) for a model with that fifth output."""
    def export_onnx(self, path: PathLike, options: OnnxExportOptions | None = None,
                    **fields: int) -> None:
        """Writes the network as ONNX (docs/python.md, "ONNX export"); keyword arguments set
        the options' fields (opset=17, batch=1). Raises ConfigError, FileError."""
    def onnx_bytes(self, options: OnnxExportOptions | None = None, **fields: int) -> bytes:
        """The ONNX file's bytes."""

class OnnxExportOptions:
    """How Model.export_onnx writes the graph; keyword construction, validate()."""

    opset: int
    batch: int
    def __init__(self, *, opset: int = 13, batch: int = 0) -> None: ...
    def validate(self) -> None: ...
    def replace(self, **changes: Any) -> OnnxExportOptions: ...
    def to_dict(self) -> dict[str, Any]: ...

class ControllerConfig:
    """The limits and settings of the Controller, CommandFilter and AsyncController (SI units);
    keyword construction, repr, ==, to_dict(), replace(), validate()."""

    max_speed: float
    max_accel: float
    max_jerk: float
    max_yaw_rate: float
    max_yaw_accel: float
    max_yaw_jerk: float
    stop_yaw_rate: float
    stop_speed: float
    object_width: float
    max_width: float | None
    max_width_speed: float
    stale_after_s: float
    period_s: float
    camera_fov_deg: float | None
    inference_threads: int
    head_precision: Literal["f32", "bf16", "int8"]
    def __init__(self, *, max_speed: float = 0.25, max_accel: float = 2.0,
                 max_jerk: float = 50.0, max_yaw_rate: float = 0.8, max_yaw_accel: float = 4.0,
                 max_yaw_jerk: float = 100.0, stop_yaw_rate: float = 0.05,
                 stop_speed: float = 0.025,
                 object_width: float = 0.05,
                 max_width: float | None = None, max_width_speed: float = 0.1,
                 stale_after_s: float = 0.2, period_s: float = 0.04,
                 camera_fov_deg: float | None = None, inference_threads: int = 1,
                 head_precision: Literal["f32", "bf16", "int8"] = "f32") -> None: ...
    def validate(self) -> None:
        """Raises ConfigError (a ValueError) naming the field, its value and the allowed range."""
    def replace(self, **changes: Any) -> ControllerConfig:
        """A copy with the given fields changed."""
    def to_dict(self) -> dict[str, Any]: ...

class Observation:
    """What the detector saw this frame (reduced to a circle when it is made)."""

    @staticmethod
    def from_mask(mask: Image, encoding: Literal["binary", "coverage"] = "binary") -> Observation:
        """A segmentation mask (H, W) uint8 at the camera image's size."""
    @staticmethod
    def from_box(box: Sequence[float], image_size: Sequence[int]) -> Observation:
        """A box (x, y, width, height) px in an image of (width, height) px."""
    @staticmethod
    def from_circle(centre: Sequence[float], radius: float,
                    image_size: Sequence[int]) -> Observation:
        """A circle (centre (x, y), radius, px) in an image of (width, height) px."""
    @staticmethod
    def from_iconic(image: Image) -> Observation:
        """An iconic image at the model's input size (copied)."""
    @staticmethod
    def none() -> Observation:
        """No detection this frame."""
    @property
    def kind(self) -> Literal["none", "circle", "iconic", "invalid"]: ...
    @property
    def has_detection(self) -> bool: ...
    @property
    def reason(self) -> str: ...
    @property
    def circle(self) -> tuple[tuple[float, float], float] | None: ...
    @property
    def source_size(self) -> tuple[int, int]: ...

class Status(enum.Enum):
    """Why a command is what it is."""

    Approaching = 0
    Converged = 1
    NoTarget = 2
    Fault = 3

class Command:
    """What the controller returns every tick."""

    @property
    def camera_linear_velocity(self) -> npt.NDArray[np.float64]:
        """m/s, camera frame (x right, y down, z the optical axis), shape (3,)."""
    @property
    def camera_yaw_rate(self) -> float:
        """rad/s about the optical axis; 0 from a model without a yaw output."""
    @property
    def gripper_width(self) -> float:
        """m, in [0, max_width]."""
    @property
    def status(self) -> Status: ...
    @property
    def reason(self) -> str: ...
    @property
    def sequence(self) -> int:
        """The tick that made it (1, 2, ...); 0 = none yet."""

class FilteredCommand:
    """The 1 kHz stage's output."""

    @property
    def base_linear_velocity(self) -> npt.NDArray[np.float64]:
        """m/s, robot base frame, shape (3,)."""
    @property
    def base_angular_velocity(self) -> npt.NDArray[np.float64]:
        """rad/s, robot base frame, shape (3,): the limited yaw rate about the optical axis."""
    @property
    def gripper_width(self) -> float: ...
    @property
    def status(self) -> Status: ...
    @property
    def reason(self) -> str: ...
    @property
    def limited(self) -> bool: ...
    @property
    def at_rest(self) -> bool: ...

class Controller:
    """The controller a robot program calls every camera frame (~25 Hz)."""

    @staticmethod
    def load(path: PathLike, config: ControllerConfig | None = None) -> Controller:
        """Loads a model written by `seegrasp train`. Raises FileError, FormatError, ConfigError
        (a config that does not validate or contradicts the model's setup)."""
    @staticmethod
    def from_model(model: Model, config: ControllerConfig | None = None,
                   name: str = "model") -> Controller:
        """A controller on a model in memory, shared (later edits of the Model do not reach it)."""
    def tick(self, observation: Observation | Image, dt: float) -> Command:
        """One control tick; an array is taken as an iconic image. dt: s since the previous
        tick. Never raises on data (bad data is a Fault command). Releases the GIL."""
    def reset(self) -> None:
        """A new approach: the Converged latch cleared, at rest, the gripper open."""
    def set_target(self, observation: Observation | Image) -> None:
        """Replaces the target image by this observation drawn as the current ones are."""
    @property
    def config(self) -> ControllerConfig:
        """The configuration in use (max_width resolved from the model)."""
    @property
    def setup(self) -> dict[str, Any]: ...
    @property
    def setup_recorded(self) -> bool: ...
    @property
    def iconic_shape(self) -> tuple[int, ...]:
        """The shape of the iconic image the policy takes."""
    @property
    def last_input(self) -> Image:
        """A copy of the last image drawn for the policy."""
    @property
    def target_image(self) -> Image:
        """A copy of the target image the policy drives toward."""
    @property
    def converged(self) -> bool: ...

class CommandFilter:
    """The 1 kHz stage: interpolation, rotation into the base frame, speed/accel/jerk limits."""

    def __init__(self, config: ControllerConfig) -> None: ...
    def update(self, latest: Command, base_R_camera: npt.ArrayLike,
               dt: float) -> FilteredCommand:
        """One step; base_R_camera: (3, 3) rotation of the camera frame in the base frame, dt in s.
        Never raises."""
    def reset(self) -> None: ...
    @property
    def last(self) -> FilteredCommand: ...
    @property
    def config(self) -> ControllerConfig: ...

class AsyncController:
    """Runs a Controller on its own thread as frames arrive (it takes the Controller over)."""

    def __init__(self, controller: Controller) -> None: ...
    def submit(self, observation: Observation | Image, capture_time_s: float) -> None:
        """The newest observation and its capture time (s, a monotonic clock)."""
    def latest(self) -> Command:
        """The newest command (sequence 0 before the first tick)."""
    def reset(self) -> None: ...
    def stop(self) -> None:
        """Stops and joins the worker (idempotent)."""
    @property
    def config(self) -> ControllerConfig: ...
    @property
    def ticks(self) -> int: ...
    @property
    def frame_ticks(self) -> int: ...
    @property
    def stale_ticks(self) -> int: ...
    @property
    def dropped(self) -> int: ...
    @property
    def last_tick_s(self) -> float: ...
    @property
    def max_tick_s(self) -> float: ...
    def __enter__(self) -> AsyncController: ...
    def __exit__(self, *exc: object) -> bool: ...

class Detector:
    """Finds the object in camera frames: Detector("hsv:H1,H2,S,V") or Detector("onnx:PATH")."""

    def __init__(self, spec: str, *, onnx_input_size: int = 640, score_threshold: float = 0.25,
                 class_id: int = -1) -> None: ...
    def detect(self, image: Image, channels: Channels = "bgr") -> dict[str, Any]:
        """{kind: none|mask|box, reason, score, class_id, box, circle} of one (H, W, 3) frame."""
    def observe(self, image: Image, channels: Channels = "bgr") -> Observation:
        """The frame's detection as an Observation (its circle, or none)."""
    def reset(self) -> None: ...
    def track_from(self, point: Sequence[float]) -> None: ...

def hsv_range_from_sample(image: Image, roi: Sequence[int], channels: Channels = "bgr") -> str:
    """The "H1,H2,S,V" range of the object inside roi (x, y, w, h) of a sample frame."""
