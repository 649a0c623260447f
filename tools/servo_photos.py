#!/usr/bin/python3
"""What a trained model commands on real photos, through `seegrasp servo` (docs/perception.md).

Two checks on Debian opencv-doc's smarties.png (sugar-coated sweets of six colours on white):

  direction  every sweet wholly inside the photo's centre square (the part the iconic image is
             cut from), picked with --pick-hsv on the square inscribed in its central 80 %: the angle
             between the settled command's in-image-plane part (vx, vy) and the sweet's offset
             from the image centre, and the sign of the forward part vz;
  size       one sweet (the middle blue one), cropped to squares of several sides around it so
             that its radius is r/side of the crop (sides that do not fit the photo skipped): the settled forward speed against that fraction, and where it
             changes sign, against the target disc's 113/480 = 0.235.

Usage: /usr/bin/python3 tools/servo_photos.py MODEL OUT_DIR [SEEGRASP]
Writes OUT_DIR/direction.csv, OUT_DIR/size.csv and prints both as markdown tables.
"""
import csv
import json
import math
import os
import subprocess
import sys

import cv2
import numpy as np

PHOTO = "/usr/share/doc/opencv-doc/examples/data/smarties.png"
TARGET_FRACTION = 113.0 / 480.0


def servo(seegrasp, model, image, roi, out_dir, name):
    json_path = os.path.join(out_dir, name + ".json")
    subprocess.run([seegrasp, "servo", "--model", model, "--image", image, "--pick-hsv",
                    ",".join(str(int(v)) for v in roi), "--json", json_path,
                    "--annotated", os.path.join(out_dir, name + ".png")],
                   check=True, stdout=subprocess.DEVNULL)
    with open(json_path) as f:
        return json.load(f)["frames"][0]


def patch(cx, cy, r):
    """The square inscribed in the sweet's central 80 %: what a user would drag over it."""
    half = 0.8 * r / math.sqrt(2)
    return (cx - half, cy - half, 2 * half, 2 * half)


def sweets(image):
    """Sweets wholly inside the centre square: (centre x, y, radius) from saturated blobs."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    mask = cv2.inRange(hsv, (0, 90, 40), (179, 255, 255))
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5)))
    h, w = mask.shape
    side = min(h, w)
    x0, y0 = (w - side) / 2, (h - side) / 2
    n, _, stats, centroids = cv2.connectedComponentsWithStats(mask)
    found = []
    for i in range(1, n):
        area = stats[i, cv2.CC_STAT_AREA]
        if area < 1200 or area > 3000:  # one sweet (touching ones merge into bigger blobs)
            continue
        cx, cy = centroids[i]
        r = math.sqrt(area / math.pi)
        if cx - r > x0 + 2 and cx + r < x0 + side - 2 and cy - r > y0 + 2 and cy + r < y0 + side - 2:
            found.append((cx, cy, r))
    return found


def main():
    model, out_dir = sys.argv[1], sys.argv[2]
    seegrasp = sys.argv[3] if len(sys.argv) > 3 else os.path.join(os.path.dirname(__file__), "..", "build", "seegrasp")
    os.makedirs(out_dir, exist_ok=True)
    image = cv2.imread(PHOTO)
    h, w = image.shape[:2]
    centre = ((w - 1) / 2, (h - 1) / 2)

    rows = []
    for k, (cx, cy, r) in enumerate(sweets(image)):
        f = servo(seegrasp, model, PHOTO, patch(cx, cy, r), out_dir, f"sweet{k}")
        c = f["steady_command"]
        det = f["detection"]["circle"]["centre"]
        off = (det[0] - centre[0], det[1] - centre[1])
        angle = math.degrees(math.acos((c["vx"] * off[0] + c["vy"] * off[1]) /
                                       (math.hypot(c["vx"], c["vy"]) * math.hypot(*off) + 1e-12)))
        rows.append({"sweet": k, "centre_x": round(det[0], 1), "centre_y": round(det[1], 1),
                     "offset_px": round(math.hypot(*off), 1), "vx": round(c["vx"], 4),
                     "vy": round(c["vy"], 4), "vz": round(c["vz"], 4),
                     "angle_deg": round(angle, 1), "status": f["steady_status"]})
    with open(os.path.join(out_dir, "direction.csv"), "w", newline="") as f:
        csv.DictWriter(f, fieldnames=list(rows[0])).writeheader()
        csv.DictWriter(f, fieldnames=list(rows[0])).writerows(rows)
    print("| sweet | centre (px) | offset (px) | settled v (m/s) | angle to the sweet | status |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['sweet']} | {r['centre_x']}, {r['centre_y']} | {r['offset_px']} | "
              f"({r['vx']:+.3f}, {r['vy']:+.3f}, {r['vz']:+.3f}) | {r['angle_deg']} deg | {r['status']} |")

    # Size: the middle blue sweet in crops of several sides, centred where servo's own detector
    # finds it in the whole photo.
    sx, sy, _ = min(sweets(image), key=lambda s: math.hypot(s[0] - 349, s[1] - 236))
    whole = servo(seegrasp, model, PHOTO, patch(sx, sy, 26), out_dir, "blue_whole")
    (cx, cy), r = whole["detection"]["circle"]["centre"], whole["detection"]["circle"]["radius"]
    size_rows, sides = [], set()
    for fraction in sorted(set(np.round(np.concatenate([np.linspace(0.16, 0.36, 11), np.linspace(0.226, 0.244, 7)]), 4))):
        side = int(round(r / fraction))
        if side in sides:
            continue
        sides.add(side)
        # Pixel-centre coordinates: the crop's centre (side - 1) / 2 lands on the sweet's centre.
        x, y = int(round(cx - (side - 1) / 2)), int(round(cy - (side - 1) / 2))
        if x < 0 or y < 0 or x + side > w or y + side > h:
            continue
        crop = image[y:y + side, x:x + side]
        path = os.path.join(out_dir, f"crop_{fraction:.3f}.png")
        cv2.imwrite(path, crop)
        f = servo(seegrasp, model, path, patch(cx - x, cy - y, r), out_dir, f"crop_{fraction:.3f}_servo")
        c = f["steady_command"]
        seen = f["detection"]["circle"]["radius"] / side
        dc = f["detection"]["circle"]["centre"]
        size_rows.append({"fraction": round(seen, 4),
                          "offset_px": round(math.hypot(dc[0] - (side - 1) / 2, dc[1] - (side - 1) / 2), 2),
                          "vx": round(c["vx"], 4), "vy": round(c["vy"], 4), "vz": round(c["vz"], 4),
                          "speed": round(math.sqrt(c["vx"] ** 2 + c["vy"] ** 2 + c["vz"] ** 2), 4),
                          "width": round(c["width"], 4), "status": f["steady_status"]})
    with open(os.path.join(out_dir, "size.csv"), "w", newline="") as f:
        csv.DictWriter(f, fieldnames=list(size_rows[0])).writeheader()
        csv.DictWriter(f, fieldnames=list(size_rows[0])).writerows(size_rows)
    print()
    print(f"| detected radius / crop side (target {TARGET_FRACTION:.3f}) | off centre (px) | settled v (m/s) | speed (m/s) | width (m) | status |")
    print("|---|---|---|---|---|---|")
    for s in size_rows:
        print(f"| {s['fraction']:.3f} | {s['offset_px']} | ({s['vx']:+.3f}, {s['vy']:+.3f}, {s['vz']:+.3f}) | "
              f"{s['speed']:.4f} | {s['width']:.4f} | {s['status']} |")


if __name__ == "__main__":
    main()
