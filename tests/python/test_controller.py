"""The control API from Python: configs, the controller on numpy observations through a short
simulated episode (a pinhole camera closing on a ball), the 1 kHz filter, the asynchronous
controller and the detectors."""

import math
import pathlib
import pickle
import subprocess
import sys
import time

import numpy as np
import pytest

import seegrasp

SIDE = 96  # the quick preset's input
FOCAL = (SIDE / 2) / math.tan(math.radians(35))  # px, a 70 deg camera
BALL_RADIUS = 0.03  # m


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    """A random-weight quick model with label ranges and a setup, as `seegrasp train` writes."""
    model = seegrasp.Model.random("quick", seed=3)
    model.label_normalization = {"action_min": [-0.4, -0.4, -0.4, 0.0],
                                 "action_max": [0.4, 0.4, 0.4, 1.0]}
    model.setup = {"gripper_max_width": 0.08}
    path = tmp_path_factory.mktemp("model") / "m.safetensors"
    model.save(path)
    return path


def test_configs_take_keywords_and_validate_with_the_cpp_messages():
    c = seegrasp.ControllerConfig(max_speed=0.1, object_width=0.06, head_precision="bf16")
    assert c.max_speed == 0.1 and c.object_width == 0.06 and c.max_accel == 2.0
    assert (c.max_yaw_rate, c.max_yaw_accel, c.max_yaw_jerk) == (0.8, 4.0, 100.0)
    with pytest.raises(seegrasp.ConfigError, match="ControllerConfig.max_yaw_rate = -1"):
        seegrasp.ControllerConfig(max_yaw_rate=-1).validate()
    assert seegrasp.ControllerConfig(**c.to_dict()) == c
    assert pickle.loads(pickle.dumps(c)) == c
    assert c.replace(max_speed=0.2).max_speed == 0.2 and c.max_speed == 0.1
    assert repr(c).startswith("ControllerConfig(max_speed=0.1, max_accel=2.0,")
    c.validate()
    with pytest.raises(seegrasp.ConfigError) as caught:
        seegrasp.ControllerConfig(max_speed=math.nan).validate()
    assert str(caught.value) == "ControllerConfig.max_speed = nan: expected a finite number > 0"
    with pytest.raises(ValueError, match="ControllerConfig.inference_threads = -1"):
        seegrasp.ControllerConfig(inference_threads=-1).validate()
    seegrasp.ControllerConfig(inference_threads=0, max_width=None).validate()  # 0: every core
    with pytest.raises(seegrasp.ConfigError, match="expected f32, bf16 or int8"):
        seegrasp.ControllerConfig(head_precision="fp16")
    with pytest.raises(TypeError, match="unexpected keyword argument 'max_sped'"):
        seegrasp.ControllerConfig(max_sped=0.1)


def test_load_refuses_what_cpp_refuses(model_file, tmp_path):
    bare = seegrasp.Model.random("quick")
    bare.save(tmp_path / "bare.safetensors")
    with pytest.raises(seegrasp.FormatError, match="bare.safetensors"):
        seegrasp.Controller.load(tmp_path / "bare.safetensors")
    with pytest.raises(seegrasp.ConfigError, match="max_width"):
        seegrasp.Controller.load(model_file, seegrasp.ControllerConfig(max_width=0.1))
    controller = seegrasp.Controller.load(model_file)
    assert controller.config.max_width == 0.08 and controller.setup["gripper_max_width"] == 0.08
    assert controller.iconic_shape == (SIDE, SIDE)


def test_a_controller_keeps_its_model_when_the_model_is_edited_later(model_file):
    model = seegrasp.Model.load(model_file)
    controller = seegrasp.Controller.from_model(model)
    model.setup = {"gripper_max_width": 0.05}
    assert controller.setup["gripper_max_width"] == 0.08
    assert model.setup["gripper_max_width"] == 0.05


def project(camera_p_ball):
    """The ball's circle (centre, radius in px) in the camera image; None when behind or out."""
    x, y, z = camera_p_ball
    if z <= BALL_RADIUS:
        return None
    centre = (SIDE / 2 - 0.5 + FOCAL * x / z, SIDE / 2 - 0.5 + FOCAL * y / z)
    return centre, FOCAL * BALL_RADIUS / z


def test_a_python_tick_loop_through_a_simulated_episode_keeps_every_limit(model_file):
    config = seegrasp.ControllerConfig(max_speed=0.15, max_accel=1.5, object_width=0.06)
    controller = seegrasp.Controller.load(model_file, config)
    dt = config.period_s
    camera_p_ball = np.array([0.02, -0.01, 0.35])
    previous, statuses = np.zeros(3), []
    for tick in range(150):
        seen = project(camera_p_ball)
        observation = (seegrasp.Observation.from_circle(seen[0], seen[1], (SIDE, SIDE))
                       if seen else seegrasp.Observation.none())
        command = controller.tick(observation, dt)
        v = command.camera_linear_velocity
        assert v.shape == (3,) and np.isfinite(v).all()
        assert np.linalg.norm(v) <= config.max_speed + 1e-9
        assert np.linalg.norm(v - previous) <= config.max_accel * dt + 1e-9
        assert config.object_width - 1e-12 <= command.gripper_width <= 0.08 + 1e-12
        assert command.sequence == tick + 1
        statuses.append(command.status)
        camera_p_ball = camera_p_ball - v * dt  # the camera moves by v (its own frame)
        previous = v
    assert statuses[0] == seegrasp.Status.Approaching
    # This random policy backs away from the ball until it leaves the view (about tick 115);
    # the controller then reports NoTarget and has ramped to a stop.
    assert statuses[-1] == seegrasp.Status.NoTarget
    assert statuses.count(seegrasp.Status.Approaching) > 50
    assert np.linalg.norm(previous) == 0.0


def test_bad_data_is_a_fault_command_never_an_exception(model_file):
    controller = seegrasp.Controller.load(model_file)
    circle = seegrasp.Observation.from_circle((48, 48), 10, (SIDE, SIDE))
    assert controller.tick(circle, math.nan).status == seegrasp.Status.Fault
    wrong = controller.tick(np.zeros((40, 40), np.uint8), 0.04)
    assert wrong.status == seegrasp.Status.Fault and wrong.reason
    nan_circle = seegrasp.Observation.from_circle((48, 48), math.nan, (SIDE, SIDE))
    assert nan_circle.kind == "invalid"
    assert controller.tick(nan_circle, 0.04).status == seegrasp.Status.Fault
    empty = seegrasp.Observation.from_mask(np.zeros((120, 160), np.uint8))
    assert empty.kind == "none" and controller.tick(empty, 0.04).status == seegrasp.Status.NoTarget
    with pytest.raises(seegrasp.ConfigError, match="mask has dtype float32"):
        seegrasp.Observation.from_mask(np.zeros((120, 160), np.float32))


def test_observations_from_masks_boxes_and_iconic_images(model_file):
    mask = np.zeros((480, 640), np.uint8)
    mask[200:260, 300:360] = 255
    (x, y), r = seegrasp.Observation.from_mask(mask).circle
    assert (x, y) == (329.5, 229.5) and r == pytest.approx(math.sqrt(3600 / math.pi))
    strided = np.zeros((480, 1280), np.uint8)
    strided[:, ::2] = mask
    assert seegrasp.Observation.from_mask(strided[:, ::2]).circle == \
        seegrasp.Observation.from_mask(mask).circle
    box = seegrasp.Observation.from_box((299.5, 199.5, 60, 60), (640, 480))
    assert box.circle[0] == (329.5, 229.5)
    controller = seegrasp.Controller.load(model_file)
    controller.tick(box, 0.04)
    iconic = controller.last_input
    assert iconic.shape == (SIDE, SIDE) and iconic.max() == 255
    again = seegrasp.Observation.from_iconic(iconic)
    assert again.kind == "iconic"
    assert controller.tick(iconic, 0.04).status == seegrasp.Status.Approaching
    np.testing.assert_array_equal(controller.last_input, iconic)


def test_the_filter_rotates_into_the_base_frame_within_its_limits(model_file):
    controller = seegrasp.Controller.load(model_file)
    rate = seegrasp.CommandFilter(controller.config)
    base_R_camera = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    command = controller.tick(seegrasp.Observation.from_circle((40, 50), 12, (SIDE, SIDE)), 0.04)
    previous, outputs = np.zeros(3), []
    for _ in range(400):
        out = rate.update(command, base_R_camera, 0.001)
        assert np.linalg.norm(out.base_linear_velocity) <= controller.config.max_speed + 1e-9
        assert np.linalg.norm(out.base_linear_velocity - previous) <= \
            controller.config.max_accel * 0.001 + 1e-9
        previous = out.base_linear_velocity
        outputs.append(out)
    # At 150 ms the output has reached the command; at 400 ms the command is older than
    # stale_after_s (0.2 s) and the output has ramped back to rest.
    np.testing.assert_allclose(outputs[149].base_linear_velocity,
                               base_R_camera @ command.camera_linear_velocity, atol=1e-9)
    assert outputs[-1].at_rest and outputs[-1].status == seegrasp.Status.Fault
    # A model without a yaw output commands no rotation, and the filter sends none.
    assert command.camera_yaw_rate == 0.0
    assert all(np.array_equal(o.base_angular_velocity, np.zeros(3)) for o in outputs)
    assert "camera_yaw_rate=0 rad/s" in repr(command)
    bad = rate.update(command, np.full((3, 3), math.nan), 0.001)
    assert bad.status == seegrasp.Status.Fault


def test_the_async_controller_accounts_for_every_frame(model_file):
    controller = seegrasp.Controller.load(model_file)
    with seegrasp.AsyncController(controller) as worker:
        with pytest.raises(ValueError, match="handed to an AsyncController"):
            controller.tick(seegrasp.Observation.none(), 0.04)
        assert worker.latest().sequence == 0
        for frame in range(20):
            worker.submit(seegrasp.Observation.from_circle((48, 40), 12, (SIDE, SIDE)),
                          frame * 0.04)
            time.sleep(0.005)
        deadline = time.monotonic() + 10
        while worker.frame_ticks + worker.dropped < 20 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert worker.frame_ticks + worker.dropped == 20
    assert worker.latest().sequence == worker.ticks


def test_detectors_find_a_coloured_ball_and_make_its_observation():
    frame = np.full((240, 320, 3), 90, np.uint8)
    yy, xx = np.mgrid[:240, :320]
    frame[(xx - 200) ** 2 + (yy - 100) ** 2 <= 30 ** 2] = (0, 120, 255)  # orange, BGR
    hsv = seegrasp.hsv_range_from_sample(frame, (170, 70, 60, 60))
    detector = seegrasp.Detector("hsv:" + hsv)
    found = detector.detect(frame)
    assert found["kind"] == "mask"
    (x, y), r = found["circle"]
    assert abs(x - 200) < 1 and abs(y - 100) < 1 and abs(r - 30) < 1.5
    observation = detector.observe(frame)
    assert observation.kind == "circle" and observation.source_size == (320, 240)
    rgb = detector.observe(np.ascontiguousarray(frame[..., ::-1]), channels="rgb")
    assert rgb.circle == observation.circle
    assert detector.observe(np.full((240, 320, 3), 90, np.uint8)).kind == "none"
    with pytest.raises(seegrasp.ConfigError, match="spec"):
        seegrasp.Detector("magic")


ONNX_FIXTURE = (pathlib.Path(__file__).resolve().parents[1] / "vision_dnn" / "fixtures"
                / "tiny_yolov5.onnx")  # tools/make_onnx_fixture.py: finds red and blue patches


def test_an_onnx_detector_finds_the_red_square_and_can_be_told_the_class():
    frame = np.full((120, 200, 3), 115, np.uint8)
    frame[22:87, 20:85] = (25, 25, 230)  # a red square, BGR (the C++ test's picture)
    frame[30:80, 118:178] = (230, 40, 25)  # a blue rectangle
    red = seegrasp.Detector("onnx:" + str(ONNX_FIXTURE), onnx_input_size=64,
                            score_threshold=0.3, class_id=0)
    assert "onnx:" in repr(red)
    found = red.detect(frame)
    assert found["kind"] == "box" and found["class_id"] == 0
    x, y, w, h = found["box"]
    assert abs(x + w / 2 - 52) < 4 and abs(y + h / 2 - 54) < 4  # the square's centre, px
    blue = seegrasp.Detector("onnx:" + str(ONNX_FIXTURE), onnx_input_size=64,
                             score_threshold=0.3, class_id=1)
    bx, by, bw, bh = blue.detect(frame)["box"]
    assert abs(bx + bw / 2 - 147.5) < 4 and abs(by + bh / 2 - 54.5) < 4
    assert red.observe(frame).kind == "circle"
    assert red.detect(np.full((120, 200, 3), 115, np.uint8))["kind"] == "none"
    with pytest.raises(seegrasp.FileError):
        seegrasp.Detector("onnx:" + str(ONNX_FIXTURE.with_name("missing.onnx")))


def test_importing_the_package_loads_neither_the_simulator_nor_hdf5_nor_mpi():
    program = ("import re, seegrasp; c = seegrasp.ControllerConfig(); "
               "print(sorted(set(re.findall(r'lib(bullet|urdf|hdf5|mpi)', "
               "open('/proc/self/maps').read(), re.I))))")
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
