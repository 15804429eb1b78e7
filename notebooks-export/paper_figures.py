#!/usr/bin/python3
# %% [markdown]
# # The source paper's Figures 8-11
#
# From a `depthgrasp simulate` output folder:
#
# - `fig8_object_trajectory.png`: the cube's position over time (camera frame; y down)
# - `fig9_thumb_force.png`: the force rendered to the thumb, camera-frame components and magnitude
# - `fig10_index_force.png`: the same for the index
# - `fig11_iteration_time.png`: compute time of each haptic step
#
#     PYTHONPATH=build/python /usr/bin/python3 notebooks-export/paper_figures.py out/demo/simulate-track --output out/demo/figures
#
# In Jupyter the defaults below (the demo's folders) are used.

# %%
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import depthgrasp as dg  # noqa: E402
from depthgrasp.notebook import arguments  # noqa: E402

a = arguments("The paper's Figures 8-11 of a depthgrasp simulate folder",
              ("simulation", "out/demo/simulate-track"), {"--output": "out/demo/figures"},
              [("--label", "", "added to the titles (e.g. 'tracker' or 'ground truth')")])
a.output.mkdir(parents=True, exist_ok=True)
obj = dg.read_object(a.simulation)
frc = dg.read_forces(a.simulation)
tim = dg.read_csv(a.simulation, "timing.csv")
suffix = f" ({a.label})" if a.label else ""

# %% [markdown]
# ## Figure 8: the cube's trajectory

# %%
fig, ax = plt.subplots(figsize=(8, 4))
for k, name in (("x_m", "x"), ("y_m", "y (down)"), ("z_m", "z")):
    ax.plot(obj["t_s"], 100 * (obj[k] - obj[k].iloc[0]), label=name)
ax.set_xlabel("time (s)")
ax.set_ylabel("cube displacement (cm)")
ax.set_title("Figure 8: object trajectory" + suffix)
ax.legend()
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(a.output / "fig8_object_trajectory.png", dpi=110)

# %% [markdown]
# ## Figures 9 and 10: the forces rendered to the fingertips

# %%
for n, finger in ((9, "thumb"), (10, "index")):
    fig, ax = plt.subplots(figsize=(8, 4))
    for c in "xyz":
        ax.plot(frc["t_s"], frc[f"{finger}_f{c}_n"], label=f"F{c}", lw=1)
    mag = np.sqrt(sum(frc[f"{finger}_f{c}_n"] ** 2 for c in "xyz"))
    ax.plot(frc["t_s"], mag, "k", label="|F|", lw=1.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force (N)")
    ax.set_title(f"Figure {n}: force on the {finger}" + suffix)
    ax.legend(ncol=4)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.output / f"fig{n}_{finger}_force.png", dpi=110)

# %% [markdown]
# ## Figure 11: compute time per haptic step

# %%
fig, ax = plt.subplots(figsize=(8, 4))
ax.plot(tim["t_s"], tim["compute_us"], lw=0.5)
ax.set_xlabel("time (s)")
ax.set_ylabel("compute time per step (us)")
ax.set_title(f"Figure 11: time per iteration, median {np.median(tim['compute_us']):.1f} us" + suffix)
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(a.output / "fig11_iteration_time.png", dpi=110)
print(f"wrote {a.output}/fig8..fig11")
