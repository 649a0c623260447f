#!/usr/bin/python3
"""The controller's tick loop on a webcam or a video file, with a detector (docs/python.md).

Every frame: the detector finds the object, its circle becomes the controller's Observation, the
controller ticks with the time since the previous frame, and the command is printed (and drawn
with --annotated). No robot moves: on a robot, send command.camera_linear_velocity (m/s, camera
frame) through seegrasp.CommandFilter at 1 kHz (docs/integration.md).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/servo_video.py \\
        --model run/model.safetensors --video clip.mp4 --pick 300,200,40,40 --annotated a.mp4
    ... --camera-device 0 --detector hsv:5,25,120,60          # a webcam, a known colour range
"""

import argparse
import sys
import time

import cv2

import seegrasp


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", required=True, help="model file from seegrasp train")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--video", help="a video file")
    source.add_argument("--camera-device", type=int,
                        help="a camera's index (OpenCV VideoCapture)")
    p.add_argument("--detector", help="hsv:H1,H2,S,V or onnx:PATH (seegrasp.Detector)")
    p.add_argument("--pick", help="X,Y,W,H: the object's box in the first frame, for its HSV range")
    p.add_argument("--object-width", type=float, default=0.05, help="m, what the gripper closes to")
    p.add_argument("--frames", type=int, default=0, help="stop after this many frames (0: all)")
    p.add_argument("--annotated",
                   help="write the frames with the command drawn (.mp4, or .avi: MJPEG)")
    return p.parse_args()


def draw(frame, observation, command):
    if observation.circle:
        (x, y), r = observation.circle
        cv2.circle(frame, (round(x), round(y)), round(r), (0, 255, 0), 2)
    vx, vy, vz = command.camera_linear_velocity
    text = (f"{command.status.name} v=({vx:+.3f},{vy:+.3f},{vz:+.3f}) m/s "
            f"w={1000 * command.gripper_width:.1f} mm")
    cv2.putText(frame, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)


def main():
    a = parse_args()
    capture = cv2.VideoCapture(a.video if a.video is not None else a.camera_device)
    ok, frame = capture.read()
    if not ok:
        sys.exit(f"servo_video: cannot read a frame from {a.video or a.camera_device}")
    if a.pick:
        roi = [int(v) for v in a.pick.split(",")]
        spec = "hsv:" + seegrasp.hsv_range_from_sample(frame, roi)
    elif a.detector:
        spec = a.detector
    else:
        sys.exit("servo_video: give --detector or --pick")
    detector = seegrasp.Detector(spec)
    controller = seegrasp.Controller.load(
        a.model, seegrasp.ControllerConfig(object_width=a.object_width))
    print(f"servo_video: {detector!r}, {controller.config.max_width * 1000:.0f} mm gripper")
    if a.pick:
        x, y, w, h = roi
        detector.track_from((x + w / 2, y + h / 2))
    fps = capture.get(cv2.CAP_PROP_FPS) or 25.0
    writer = None
    if a.annotated:
        codec = "MJPG" if a.annotated.endswith(".avi") else "mp4v"
        writer = cv2.VideoWriter(a.annotated, cv2.VideoWriter_fourcc(*codec), fps,
                                 (frame.shape[1], frame.shape[0]))
    # Video files: the frames' own spacing; a camera: the time between reads.
    previous = time.monotonic()
    count = 0
    while ok:
        now = time.monotonic()
        dt = 1.0 / fps if a.video is not None else max(now - previous, 1e-3)
        previous = now
        observation = detector.observe(frame)
        command = controller.tick(observation, dt)
        print(f"{count:5d} {command.status.name:11s} {observation.reason:24s} "
              f"v={command.camera_linear_velocity.round(4)} w={command.gripper_width:.4f}")
        if writer is not None:
            draw(frame, observation, command)
            writer.write(frame)
        count += 1
        if a.frames and count >= a.frames:
            break
        ok, frame = capture.read()
    if writer is not None:
        writer.release()
    print(f"servo_video: {count} frames")


if __name__ == "__main__":
    main()
