#!/usr/bin/env python3
"""Shows a fakenect recording's RGB registered onto its depth image, for labelling.

Every depth pixel is back-projected through a calibration's depth camera and
depth model, moved into the RGB camera by the calibration's extrinsics (plus
--shift-mm, for a calibration of another sensor) and coloured from the RGB
frame nearest in time. Depth edges (steps over 3 cm, and the borders of
pixels without depth) are drawn in green over a crop, with pixel ticks, so a
label can be read off in depth pixels.

    python3 register_rgb.py --depth ../../../shared/datasets/fakenect-table-hands \\
        --rgb DIR_WITH_r-*.ppm --calibration ../../calibration/rgbdemo.yaml \\
        --shift-mm 12 -12 --frame 0 --crop 300 235 400 305 --scale 6 -o fist.png

Needs Debian's python3-opencv and python3-numpy.
"""
import argparse
import glob
import os

import cv2
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--depth", required=True, help="fakenect folder with INDEX.txt and d-*.pgm")
    ap.add_argument("--rgb", required=True, help="folder with the recording's r-*.ppm")
    ap.add_argument("--calibration", required=True, help="depthgrasp calibration YAML")
    ap.add_argument("--shift-mm", nargs=2, type=float, default=(0, 0),
                    help="added to the depth-from-RGB translation's x and y")
    ap.add_argument("--frame", type=int, required=True, help="depth frame index (INDEX.txt order)")
    ap.add_argument("--crop", nargs=4, type=int, default=(0, 0, 640, 480), metavar=("U0", "V0", "U1", "V1"))
    ap.add_argument("--scale", type=int, default=4)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()

    names = [l.strip() for l in open(os.path.join(a.depth, "INDEX.txt")) if l.startswith("d-")]
    rgbs = sorted(glob.glob(os.path.join(a.rgb, "r-*.ppm")))
    rgb_t = np.array([float(os.path.basename(f).split("-")[1]) for f in rgbs])
    fs = cv2.FileStorage(a.calibration, cv2.FILE_STORAGE_READ)
    cam = lambda n: (fs.getNode(n).getNode("camera_matrix").mat(),
                     fs.getNode(n).getNode("distortion_coefficients").mat())
    kd, dd = cam("depth_camera")
    kr, dr = cam("rgb_camera")
    rot = fs.getNode("depth_from_rgb").getNode("rotation").mat()
    t = fs.getNode("depth_from_rgb").getNode("translation_m").mat().ravel()
    t = t + np.array([a.shift_mm[0], a.shift_mm[1], 0]) / 1000
    model = fs.getNode("depth_model")
    if model.getNode("type").string() != "inverse_disparity":
        raise SystemExit(f"{a.calibration}: depth_model.type: expected inverse_disparity")
    c0, c1 = model.getNode("c0_per_m").real(), model.getNode("c1_per_m").real()

    name = names[a.frame]
    raw = np.frombuffer(open(os.path.join(a.depth, name), "rb").read()[17:], dtype="<u2")
    raw = raw.reshape(480, 640).astype(float)
    z = np.where(raw < 2047, 1.0 / (c0 + c1 * raw), np.nan)
    u, v = np.meshgrid(np.arange(640), np.arange(480))
    pix = np.stack([u.ravel(), v.ravel()], 1).astype(np.float64).reshape(-1, 1, 2)
    ray = cv2.undistortPoints(pix, kd, dd).reshape(-1, 2)
    zf = z.ravel()
    ok = ~np.isnan(zf)
    xyz = np.stack([ray[:, 0] * zf, ray[:, 1] * zf, zf], 1)[ok]
    # depth_from_rgb maps RGB-camera points into the depth camera: x_d = R x_rgb + t.
    p, _ = cv2.projectPoints(((xyz - t) @ rot).reshape(-1, 1, 3), np.zeros(3), np.zeros(3), kr, dr)
    mx = np.full(640 * 480, -1.0, np.float32)
    my = np.full(640 * 480, -1.0, np.float32)
    mx[ok], my[ok] = p[:, 0, 0], p[:, 0, 1]
    image = cv2.imread(rgbs[int(np.argmin(abs(rgb_t - float(name.split("-")[1]))))])
    reg = cv2.remap(image, mx.reshape(480, 640), my.reshape(480, 640), cv2.INTER_LINEAR)

    zz = np.nan_to_num(z, nan=0)
    edge = np.zeros(z.shape, bool)
    for dv, du in ((0, 1), (1, 0)):
        edge |= np.abs(zz - np.roll(zz, (-dv, -du), (0, 1))) > 0.03
    u0, v0, u1, v1 = a.crop
    s = a.scale
    size = ((u1 - u0) * s, (v1 - v0) * s)
    out = cv2.resize(reg[v0:v1, u0:u1], size, interpolation=cv2.INTER_NEAREST)
    e = cv2.resize(edge[v0:v1, u0:u1].astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
    out[e] = (0.5 * out[e] + (0, 127, 0)).astype(np.uint8)
    for x in range(u0 - u0 % 5 + 5, u1, 5):
        cv2.line(out, ((x - u0) * s, 0), ((x - u0) * s, 4 if x % 10 else 12), (255, 255, 255), 1)
        if x % 10 == 0:
            cv2.putText(out, str(x), ((x - u0) * s + 2, 26), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 255, 255), 1)
    for y in range(v0 - v0 % 5 + 5, v1, 5):
        cv2.line(out, (0, (y - v0) * s), (4 if y % 10 else 12, (y - v0) * s), (255, 255, 255), 1)
        if y % 10 == 0:
            cv2.putText(out, str(y), (16, (y - v0) * s + 4), cv2.FONT_HERSHEY_PLAIN, 0.8, (0, 255, 255), 1)
    cv2.imwrite(a.output, out)


if __name__ == "__main__":
    main()
