#!/usr/bin/python3
# %% [markdown]
# # Calibration report
#
# From a calibration written by `depthgrasp calibrate` (its `<name>_report.json`
# beside it): the reprojection error of every view, the fitted intrinsics with
# their standard deviations, and the depth model's residual against distance,
# drawn into `calibration_report.png`.
#
#     PYTHONPATH=build/python /usr/bin/python3 notebooks-export/calibration_report.py out/demo/calibration.yaml --output out/demo/figures
#
# In Jupyter the defaults below are used.

# %%
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import depthgrasp as dg  # noqa: E402
from depthgrasp.notebook import arguments  # noqa: E402

a = arguments("The report of a depthgrasp calibration", ("calibration", "out/demo/calibration.yaml"),
              {"--output": "out/demo/figures"})
a.output.mkdir(parents=True, exist_ok=True)
calib = dg.load_calibration(str(a.calibration))
report = dg.read_summary(a.calibration.parent, a.calibration.stem + "_report.json")["report"]
cam = calib.depth_camera
print(f"depth camera {cam.width}x{cam.height}: fx {cam.fx:.2f} fy {cam.fy:.2f} cx {cam.cx:.2f} cy {cam.cy:.2f}")
print(f"depth model {calib.depth_model.type}: {calib.depth_model.parameters}")

# %% [markdown]
# ## Per view, the intrinsics and the depth residual

# %%
views = report["intrinsics"]["views"]
values, stddev = report["intrinsics"]["values"], report["intrinsics"]["stddev"]
fig, axes = plt.subplots(1, 3, figsize=(17, 4.2), gridspec_kw={"width_ratios": [1.3, 1, 1]})
ax = axes[0]
colors = ["tab:blue" if v["used"] else "tab:gray" for v in views]
ax.bar(range(len(views)), [v["rms_px"] if v["used"] else 0 for v in views], color=colors)
ax.set_xticks(range(len(views)), [v["name"].split("-")[0] for v in views], rotation=90, fontsize=7)
ax.set_ylabel("reprojection RMS (px)")
ax.set_title(f"{sum(v['used'] for v in views)} of {len(views)} views used, "
             f"RMS {report['intrinsics']['rms_px']:.3f} px")
ax.grid(alpha=0.3, axis="y")

ax = axes[1]
names = [k for k in ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3") if k in values]
ax.axis("off")
table = ax.table(cellText=[[k, f"{values[k]:.4f}", f"{stddev.get(k, float('nan')):.4f}"] for k in names],
                 colLabels=["parameter", "value", "std. dev."], loc="center", cellLoc="right")
table.scale(1, 1.3)
ax.set_title("depth camera intrinsics (px; distortion unitless)")

ax = axes[2]
depth = report.get("depth_model")
if depth and depth.get("rms_by_distance"):
    bins = depth["rms_by_distance"]
    ax.plot([b["z_m"] for b in bins], [1000 * b["rms_m"] for b in bins], marker="o")
    ax.set_title(f"depth model {depth['type']}: RMS {1000 * depth['rms_m']:.2f} mm")
else:
    ax.set_title("no depth model fitted")
ax.set_xlabel("distance (m)")
ax.set_ylabel("plane residual RMS (mm)")
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(a.output / "calibration_report.png", dpi=110)
print(f"wrote {a.output}/calibration_report.png")
