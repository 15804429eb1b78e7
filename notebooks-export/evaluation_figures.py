#!/usr/bin/python3
"""Tracker accuracy figures from a `depthgrasp evaluate` output folder (errors.csv).

error_cdf.png, error_over_time.png, error_vs_distance.png for the thumb and index tips.

    /usr/bin/python3 notebooks-export/evaluation_figures.py out/demo/evaluate --output out/demo/figures
"""
import argparse
import csv
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("evaluation", type=pathlib.Path)
    p.add_argument("--output", type=pathlib.Path, required=True)
    a = p.parse_args()
    a.output.mkdir(parents=True, exist_ok=True)
    with open(a.evaluation / "errors.csv") as f:
        rows = list(csv.DictReader(f))
    tips = ("thumb_tip", "index_tip")
    data = {t: np.array([[float(r["frame"]), float(r["gt_z_m"]), float(r["error_3d_mm"])] for r in rows if r["point"] == t])
            for t in tips}

    fig, ax = plt.subplots(figsize=(6, 4))
    for t in tips:
        e = np.sort(data[t][:, 2]) if len(data[t]) else np.array([])
        ax.plot(e, np.linspace(0, 1, len(e)), label=f"{t}: median {np.median(e):.1f} mm")
    ax.set_xlabel("3D error (mm)")
    ax.set_ylabel("share of frames")
    ax.set_xlim(0, 60)
    ax.set_title("Error CDF")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.output / "error_cdf.png", dpi=110)

    fig, ax = plt.subplots(figsize=(8, 4))
    for t in tips:
        if len(data[t]):
            ax.plot(data[t][:, 0], data[t][:, 2], label=t, lw=1)
    ax.set_xlabel("frame")
    ax.set_ylabel("3D error (mm)")
    ax.set_title("Error over time")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.output / "error_over_time.png", dpi=110)

    fig, ax = plt.subplots(figsize=(6, 4))
    for t in tips:
        if len(data[t]):
            ax.scatter(data[t][:, 1], data[t][:, 2], s=6, label=t)
    ax.set_xlabel("true depth (m)")
    ax.set_ylabel("3D error (mm)")
    ax.set_title("Error against distance")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.output / "error_vs_distance.png", dpi=110)
    print(f"wrote {a.output}/error_*.png")


if __name__ == "__main__":
    main()
