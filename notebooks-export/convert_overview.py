#!/usr/bin/python3
# %% [markdown]
# # Overview of converted clouds
#
# From a `depthgrasp convert` output folder of organized PCD files: the depth
# image (z in metres) of the first, middle and last frame, and the share of
# pixels without depth per frame, read from the PCD files themselves (an
# independent reader of what convert wrote) and the folder's summary.json.
#
#     PYTHONPATH=build/python /usr/bin/python3 notebooks-export/convert_overview.py out/demo/clouds --output out/demo/figures/convert_overview.png
#
# In Jupyter the defaults below (the demo's folders) are used.

# %%
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import depthgrasp as dg  # noqa: E402
from depthgrasp.notebook import arguments  # noqa: E402


def read_pcd(path):
    """Returns (width, height, structured array) of a PCL PCD file (ascii or binary)."""
    data = path.read_bytes()
    header, offset = {}, 0
    while True:
        end = data.index(b"\n", offset)
        line = data[offset:end].decode("ascii").strip()
        offset = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        header[key] = values
        if key == "DATA":
            break
    fields, sizes, types = header["FIELDS"], [int(s) for s in header["SIZE"]], header["TYPE"]
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(fields))]
    kinds = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 4): "<u4", ("I", 4): "<i4"}
    dtype = np.dtype([(f if f != "_" else f"pad{i}", kinds[(t, s)], (c,)) for i, (f, s, t, c) in
                      enumerate(zip(fields, sizes, types, counts))])
    width, height = int(header["WIDTH"][0]), int(header["HEIGHT"][0])
    if header["DATA"][0] == "binary":
        points = np.frombuffer(data, dtype=dtype, count=width * height, offset=offset)
    elif header["DATA"][0] == "ascii":
        points = np.loadtxt(data[offset:].decode().splitlines(), dtype=np.float64)
        return width, height, points[:, fields.index("z")]
    else:
        sys.exit(f"{path}: compressed PCD is not supported by this script")
    return width, height, points["z"][:, 0]


# %%
args = arguments("Overview of a depthgrasp convert folder of organized PCD files",
                 ("folder", "out/demo/clouds"), {"--output": "out/demo/figures/convert_overview.png"})
files = sorted(args.folder.glob("frame_*.pcd"))
if not files:
    sys.exit(f"{args.folder}: no frame_*.pcd files (run depthgrasp convert --format pcd --organized)")
summary = dg.read_summary(args.folder)
invalid = []
images = {}
for i, f in enumerate(files):
    w, h, z = read_pcd(f)
    if h == 1:
        sys.exit(f"{f}: not an organized cloud (convert with --organized)")
    invalid.append(float(np.mean(~np.isfinite(z))))
    if i in (0, len(files) // 2, len(files) - 1):
        images[f.stem] = z.reshape(h, w)

# %% [markdown]
# ## Depth of three frames, and the pixels without depth

# %%
fig, axes = plt.subplots(1, 4, figsize=(20, 4), gridspec_kw={"width_ratios": [1, 1, 1, 0.8]})
lo, hi = summary["summary"]["depth_min_m"], summary["summary"]["depth_max_m"]
for ax, (name, img) in zip(axes[:3], images.items()):
    im = ax.imshow(img, cmap="turbo", vmin=lo, vmax=hi)
    ax.set_title(f"{name}: z (m)")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    fig.colorbar(im, ax=ax, fraction=0.035)
axes[3].plot(range(len(invalid)), [100 * s for s in invalid], marker="o", ms=3)
axes[3].set_xlabel("frame")
axes[3].set_ylabel("pixels without depth (%)")
axes[3].set_title(f"{summary['summary']['frames_written']} frames, depthgrasp {summary['version']}")
axes[3].grid(alpha=0.3)
fig.tight_layout()
args.output.parent.mkdir(parents=True, exist_ok=True)
fig.savefig(args.output, dpi=110)
print(f"wrote {args.output}")
