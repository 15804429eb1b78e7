#!/usr/bin/env python3
"""Shows a fakenect recording's RGB registered onto its depth image, for labelling.

Each depth pixel of a crop is back-projected through a calibration (the
project's reader, depth model and back-projection), moved into the RGB camera
by the calibration's extrinsics (plus --shift-mm, for a calibration of another
sensor), projected by its RGB camera and coloured from the RGB frame nearest
in time. Depth edges (steps over 3 cm, and the borders of pixels without
depth) are drawn in green over the crop, with pixel ticks, so a label can be
read off in depth pixels.

    PYTHONPATH=build/python python3 datasets/labels/register_rgb.py \\
        --depth ../shared/datasets/fakenect-table-hands --rgb DIR_WITH_r-*.ppm \\
        --calibration calibration/rgbdemo.yaml --shift-mm 12 -12 \\
        --frame 0 --crop 300 235 400 305 --scale 6 -o fist.png

Needs the built Python module and Debian's python3-opencv.
"""
import argparse
import glob
import os

import cv2
import numpy as np

import depthgrasp


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--depth", required=True, help="fakenect folder (the depth frames)")
    ap.add_argument("--rgb", required=True, help="folder with the recording's r-*.ppm")
    ap.add_argument("--calibration", required=True, help="calibration YAML or preset:NAME")
    ap.add_argument("--shift-mm", nargs=2, type=float, default=(0, 0),
                    help="added to the depth-from-RGB translation's x and y")
    ap.add_argument("--frame", type=int, required=True, help="depth frame index (INDEX.txt order)")
    ap.add_argument("--crop", nargs=4, type=int, default=(0, 0, 640, 480), metavar=("U0", "V0", "U1", "V1"))
    ap.add_argument("--scale", type=int, default=4)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()

    calib = depthgrasp.load_calibration(a.calibration)
    if calib.rgb_camera is None:
        raise SystemExit(f"{a.calibration}: rgb_camera: expected one, to register RGB with")
    frame = depthgrasp.open_recording(a.depth, rgb=False, accel=False)[a.frame]
    xyz = depthgrasp.BackProjector(calib).xyz(frame.raw)
    # depth_from_rgb maps RGB-camera points into the depth camera: x_d = R x_rgb + t.
    pose = calib.depth_from_rgb
    rot, t = pose[:3, :3], pose[:3, 3] + np.array([a.shift_mm[0], a.shift_mm[1], 0]) / 1000

    rgbs = sorted(glob.glob(os.path.join(a.rgb, "r-*.ppm")))
    if not rgbs:
        raise SystemExit(f"{a.rgb}: expected r-*.ppm RGB frames")
    rgb_t = np.array([float(os.path.basename(f).split("-")[1]) for f in rgbs])
    image = cv2.imread(rgbs[int(np.argmin(abs(rgb_t - frame.host_s)))])

    u0, v0, u1, v1 = a.crop
    crop = xyz[v0:v1, u0:u1]
    mx = np.full(crop.shape[:2], -1.0, np.float32)
    my = np.full(crop.shape[:2], -1.0, np.float32)
    for (v, u) in zip(*np.nonzero(~np.isnan(crop[:, :, 2]))):
        mx[v, u], my[v, u] = calib.rgb_camera.project(rot.T @ (crop[v, u] - t))
    reg = cv2.remap(image, mx, my, cv2.INTER_LINEAR)

    z = np.nan_to_num(xyz[:, :, 2], nan=0)
    edge = np.zeros(z.shape, bool)
    for dv, du in ((0, 1), (1, 0)):
        edge |= np.abs(z - np.roll(z, (-dv, -du), (0, 1))) > 0.03
    s = a.scale
    size = ((u1 - u0) * s, (v1 - v0) * s)
    out = cv2.resize(reg, size, interpolation=cv2.INTER_NEAREST)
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
