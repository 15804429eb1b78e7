#!/usr/bin/python3
# %% [markdown]
# # Calibration report
#
# The figure `depthgrasp calibrate` writes beside its calibration
# (`<name>_report.png`), drawn from the report JSON alone (`<name>_report.json`):
#
# - the reprojection RMS of every view, with the rejected, pose-only and
#   boardless views marked;
# - where the corners were seen over each image, so that a user sees where the
#   lens distortion is extrapolated;
# - the reprojection residuals across the image;
# - the plane residual against distance with the Kinect's axial noise beside it
#   (Nguyen, Izadi and Lovell 2012), with and without the disparity distortion
#   on the views held out of the fit;
# - the fitted disparity distortion map D and its decay with the raw code;
# - the headline numbers, each with its standard deviation.
#
#     /usr/bin/python3 notebooks-export/calibration_report.py out/demo/calibration/calibration_report.json --output out/demo/figures
#
# In Jupyter the defaults below are used.

# %%
import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

parser = argparse.ArgumentParser(description="The report figure of a depthgrasp calibration")
parser.add_argument("report", nargs="?", default="out/demo/calibration/calibration_report.json",
                    help="<name>_report.json written by depthgrasp calibrate (or the calibration "
                         "<name>.yaml beside it)")
parser.add_argument("--output", default=None, help="PNG to write (default: beside the report)")
parser.add_argument("--name", default=None, help="the report's name in the title (default: its file name)")
a = parser.parse_args(sys.argv[1:] if "ipykernel" not in sys.modules else [])
report_path = Path(a.report)
if report_path.suffix in (".yaml", ".yml"):
    report_path = report_path.with_name(report_path.stem + "_report.json")
summary = json.loads(report_path.read_text())
report = summary["report"]
out = Path(a.output) if a.output else report_path.with_suffix(".png")
if out.suffix != ".png":
    out.mkdir(parents=True, exist_ok=True)
    out = out / "calibration_report.png"
intr = report["intrinsics"]
depth = report.get("depth_model")
coverage = report.get("coverage", {})
camera_name = coverage.get("camera", "camera")


def nguyen_sigma_m(z):
    """Kinect v1 axial noise at normal incidence (Nguyen, Izadi and Lovell 2012)."""
    return 0.0012 + 0.0019 * (z - 0.4) ** 2


# %% [markdown]
# ## The figure: six panels

# %%
fig = plt.figure(figsize=(19, 11))
grid = fig.add_gridspec(2, 3, hspace=0.38, wspace=0.3)

# Per-view reprojection RMS.
ax = fig.add_subplot(grid[0, 0])
views = intr["views"]
no_board = set(report.get("views_without_board", []))
names = [v["name"].split("-")[0] for v in views]
rms = [v["rms_px"] for v in views]
kind = ["used" if v["used"] else "pose only" if v["pose_only"] else
        "no board" if v["name"] in no_board else "rejected" for v in views]
colours = {"used": "tab:blue", "pose only": "tab:orange", "rejected": "tab:red", "no board": "lightgray"}
for k, c in colours.items():
    idx = [i for i, t in enumerate(kind) if t == k]
    if idx:
        ax.bar(idx, [rms[i] if k != "no board" else 0.02 for i in idx], color=c,
               label=f"{k} ({len(idx)})")
ax.axhline(intr["rms_px"], color="k", lw=0.8, ls="--", label=f"overall {intr['rms_px']:.3f} px")
ax.set_xticks(range(len(views)), names, rotation=90, fontsize=6)
ax.set_ylabel(f"reprojection RMS, {camera_name} (px)")
ax.set_title(f"{kind.count('used')} of {len(views)} views fit the intrinsics")
ax.legend(fontsize=8)
ax.grid(alpha=0.3, axis="y")

# Corner coverage.
ax = fig.add_subplot(grid[0, 1])
w, h = coverage.get("width", 640), coverage.get("height", 480)
for v in coverage.get("views", []):
    c = np.array(v["corners"]).reshape(-1, 2)
    if len(c):
        ax.plot(c[:, 0], c[:, 1], ".", ms=2.5,
                color="tab:blue" if v["used"] else "tab:orange" if v["pose_only"] else "tab:red")
ax.set_xlim(0, w)
ax.set_ylim(h, 0)
ax.set_aspect("equal")
ax.set_xlabel("u (px)")
ax.set_ylabel("v (px)")
ax.set_title(f"corners seen in the {camera_name} image ({w}x{h})\nblue: views used, orange: pose only, red: rejected",
             fontsize=10)
ax.grid(alpha=0.3)

# Reprojection residuals across the image: RMS per cell, arrows for the mean.
ax = fig.add_subplot(grid[0, 2])
cells = 8
sum_sq = np.zeros((cells * h // w or 1, cells))
mean = np.zeros(sum_sq.shape + (2,))
count = np.zeros(sum_sq.shape)
for v in coverage.get("views", []):
    if not v["used"]:
        continue
    c = np.array(v["corners"]).reshape(-1, 2)
    r = np.array(v["residuals"]).reshape(-1, 2)
    for (u, vv), (du, dv) in zip(c, r):
        i = min(int(vv / h * sum_sq.shape[0]), sum_sq.shape[0] - 1)
        j = min(int(u / w * cells), cells - 1)
        sum_sq[i, j] += du * du + dv * dv
        mean[i, j] += (du, dv)
        count[i, j] += 1
with np.errstate(invalid="ignore", divide="ignore"):
    cell_rms = np.sqrt(sum_sq / count)
    mean /= count[..., None]
im = ax.imshow(cell_rms, extent=(0, w, h, 0), cmap="viridis", vmin=0)
fig.colorbar(im, ax=ax, fraction=0.035, label="RMS (px)")
ys, xs = (np.arange(sum_sq.shape[0]) + 0.5) * h / sum_sq.shape[0], (np.arange(cells) + 0.5) * w / cells
X, Y = np.meshgrid(xs, ys)
ok = count > 0
if ok.any():
    # Arrows: the mean residual of each cell, the longest drawn 0.4 cells long.
    longest = max(float(np.max(np.hypot(mean[..., 0][ok], mean[..., 1][ok]))), 1e-9)
    gain = 0.4 * (w / cells) / longest
    ax.quiver(X[ok], Y[ok], gain * mean[..., 0][ok], gain * mean[..., 1][ok], color="w",
              angles="xy", scale_units="xy", scale=1, width=0.006)
    ax.set_title(f"reprojection residual across the image: RMS per cell\n"
                 f"arrows: mean residual, the longest {longest:.3f} px (empty: no corners)", fontsize=10)
else:
    ax.set_title("reprojection residual across the image: no corners")
ax.set_xlabel("u (px)")
ax.set_ylabel("v (px)")

# Plane residual against distance.
ax = fig.add_subplot(grid[1, 0])
if depth and depth.get("rms_by_distance"):
    def plot_bins(bins, **kw):
        ax.plot([b["z_m"] for b in bins], [1000 * b["rms_m"] for b in bins], marker="o", **kw)
    val = depth.get("validation") or {}
    held = val.get("held_out", {})
    if held:
        plot_bins(held["without_distortion"]["rms_by_distance"], color="tab:red",
                  label=f"held out, model alone ({1000 * held['without_distortion']['rms_m']:.2f} mm)")
        plot_bins(held["with_distortion"]["rms_by_distance"], color="tab:green",
                  label=f"held out, with D ({1000 * held['with_distortion']['rms_m']:.2f} mm)")
    plot_bins(depth["rms_by_distance"], color="tab:blue",
              label=f"all views, as calibrated ({1000 * depth['rms_m']:.2f} mm)")
    zs = np.linspace(0.4, max(b["z_m"] for b in depth["rms_by_distance"]) + 0.2, 100)
    ax.plot(zs, 1000 * nguyen_sigma_m(zs), "k--", label="Kinect axial noise (Nguyen 2012)")
    ax.plot(zs, 1250 * nguyen_sigma_m(zs), "k:", lw=0.8, label="1.25x that")
    top = max(1000 * b["rms_m"] for b in depth["rms_by_distance"])
    ax.set_ylim(0, 1.6 * top)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"depth model {depth['type']}: plane residual against distance")
else:
    ax.set_title("no depth model fitted")
ax.set_xlabel("distance (m)")
ax.set_ylabel("plane residual RMS (mm)")
ax.grid(alpha=0.3)

# The disparity distortion and its decay.
ax = fig.add_subplot(grid[1, 1])
dd = depth.get("disparity_distortion") if depth else None
if dd:
    nodes = np.array(dd["nodes"])
    W, H = dd["image_size"]
    lim = max(abs(nodes.min()), abs(nodes.max()))
    im = ax.imshow(nodes, extent=(0, W, H, 0), cmap="RdBu_r", vmin=-lim, vmax=lim,
                   interpolation="bilinear")
    fig.colorbar(im, ax=ax, fraction=0.035, label=f"D (raw codes at code {dd['reference_code']:.0f})")
    inset = ax.inset_axes([0.62, 0.08, 0.34, 0.3])
    codes = np.linspace(450, 1050, 50)
    inset.plot(codes, np.exp(dd["alpha0"] - dd["alpha1"] * codes), color="k")
    inset.set_title("decay exp(a0 - a1 d)", fontsize=7)
    inset.tick_params(labelsize=6)
    inset.set_xlabel("raw code", fontsize=6)
    ax.set_title(f"disparity distortion D ({nodes.shape[1]}x{nodes.shape[0]} nodes), "
                 f"{nodes.min():.1f} to {nodes.max():.1f} codes")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
else:
    ax.axis("off")
    why = ""
    if depth:
        notes = [n for n in depth.get("notes", []) if "disparity distortion" in n]
        why = "\n".join(notes)
    if report.get("layout") != "rgb":
        why = "(the rgb layout fits one, with the panel planes)"
    ax.text(0.5, 0.5, "no disparity distortion in this calibration\n" + why, ha="center",
            va="center", wrap=True, fontsize=9, transform=ax.transAxes)

# Headline numbers with their standard deviations.
ax = fig.add_subplot(grid[1, 2])
ax.axis("off")
rows = []
vals, sds = intr["values"], intr["stddev"]
for k in ("fx", "fy", "cx", "cy"):
    rows.append([f"{camera_name} {k} (px)", f"{vals[k]:.2f}", f"{sds.get(k, math.nan):.2f}"])
for k in ("k1", "k2", "p1", "p2", "k3"):
    if k in vals:
        rows.append([f"{camera_name} {k}", f"{vals[k]:.4f}", f"{sds.get(k, math.nan):.4f}"])
stereo = report.get("stereo")
if stereo:  # the ir layout with RGB images: the RGB camera and its pose
    rv, rs = stereo["rgb"]["values"], stereo["rgb"]["stddev"]
    for k in ("fx", "fy", "cx", "cy"):
        rows.append([f"RGB camera {k} (px)", f"{rv[k]:.2f}", f"{rs.get(k, math.nan):.2f}"])
    pose = stereo["rgb_from_depth"]
    for i, k in enumerate(("tx_m", "ty_m", "tz_m")):
        rows.append([f"rgb_from_depth {k[:2]} (mm)", f"{1000 * pose['translation_m'][i]:.2f}",
                     f"{1000 * pose['stddev'].get(k, math.nan):.3f}"])
if depth and "parameters" in depth:  # the ir layout's depth model
    for k, v in depth["parameters"].items():
        if k in depth.get("stddev", {}):
            rows.append([f"depth model {k}", f"{v:.6g}", f"{depth['stddev'][k]:.2g}"])
if depth and "depth_camera" in depth:
    dsd = depth.get("stddev", {})
    for k in ("fx", "fy", "cx", "cy"):
        rows.append([f"depth camera {k} (px)", f"{depth['depth_camera'][k]:.2f}",
                     f"{dsd.get(k, math.nan):.2f}"])
    t = depth["depth_from_rgb"]["translation_m"]
    for i, k in enumerate(("tx_m", "ty_m", "tz_m")):
        rows.append([f"depth_from_rgb {k[:2]} (mm)", f"{1000 * t[i]:.2f}",
                     f"{1000 * dsd.get(k, math.nan):.2f}"])
    for k in ("c0_per_m", "c1_per_m"):
        if k in depth.get("depth_model", {}):
            rows.append([k, f"{depth['depth_model'][k]:.6g}", f"{dsd.get(k, math.nan):.2g}"])
    if dd:
        rows.append(["D decay alpha1 (per code)", f"{dd['alpha1']:.5f}",
                     f"{dsd.get('alpha1', math.nan):.5f}"])
table = ax.table(cellText=rows, colLabels=["", "value", "std. dev."], cellLoc="right",
                 colWidths=[0.5, 0.25, 0.25], bbox=[0.0, 0.0, 1.0, 0.95])
table.auto_set_font_size(False)
table.set_fontsize(8)
ax.set_title("the calibration, each number with its standard deviation", fontsize=10)
notes = report.get("notes", [])
if notes:
    fig.text(0.01, 0.005, "\n".join("- " + n for n in notes[:6]), fontsize=7.5, va="bottom")
fig.suptitle(f"depthgrasp calibrate --layout {report.get('layout', '?')}: {a.name or report_path.name}",
             fontsize=13)
fig.savefig(out, dpi=100, bbox_inches="tight")
print(f"wrote {out}")
