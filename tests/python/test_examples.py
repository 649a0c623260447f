"""examples/python run as a user runs them (small arguments): they must not rot."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

import seegrasp

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


def run(script, *args):
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)],
                          capture_output=True, text=True, env=os.environ)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_servo_video_ticks_on_every_frame_of_a_video(tmp_path):
    video = tmp_path / "ball.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 25, (320, 240))
    yy, xx = np.mgrid[:240, :320]
    for k in range(12):
        frame = np.full((240, 320, 3), 90, np.uint8)
        frame[(xx - 120 - 4 * k) ** 2 + (yy - 110) ** 2 <= 25 ** 2] = (0, 120, 255)
        writer.write(frame)
    writer.release()
    model = seegrasp.Model.random("quick", seed=1)
    model.label_normalization = {"action_min": [-0.3, -0.3, -0.3, 0], "action_max": [0.3] * 3 + [1]}
    model.setup = {"gripper_max_width": 0.08}
    model.save(tmp_path / "m.safetensors")
    out = run("servo_video.py", "--model", tmp_path / "m.safetensors", "--video", video,
              "--pick", "105,95,30,30", "--annotated", tmp_path / "annotated.avi")
    lines = [l for l in out.splitlines() if l[:5].strip().isdigit()]
    assert len(lines) == 12 and all("Approaching" in l for l in lines), out
    assert "servo_video: 12 frames" in out
    assert cv2.VideoCapture(str(tmp_path / "annotated.avi")).read()[0]


def test_eval_sweep_writes_one_row_per_point(tmp_path):
    out = run("eval_sweep.py", "--controller", "expert", "--tilt", "0,10", "--gripper", "virtual",
              "--episodes", 1, "--threads", 2, "--figure", tmp_path / "sweep.png")
    with open(tmp_path / "sweep.csv", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["tilt", "success_rate", "final_error_mm_median"]
    assert [float(r[0]) for r in rows[1:]] == [0.0, 10.0]
    assert "tilt    0.0: success" in out
