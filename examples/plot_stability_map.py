"""
A delay-gain stability map of P+d
=================================

The P+d law (``controller.law = "pd"``, damping B = 20 N m s/rad) swept over a
6 x 6 grid of one-way delay (0 to 0.4 s, both ways) and stiffness K (10 to
1000 N m/rad) with ``telesurg.sweep``: 36 runs of the paper's scenario,
shortened to 5 s each (the paper runs 20 s). The map shows the RMS sync error
of the runs that finished, marks the runs that diverged, and draws Nuno et
al.'s sufficient condition 4 B^2 > K^2 (T_f + T_b)^2 from
``telesurg.theory.STABILITY``.
"""

# %%
# The sweep
# ---------
# ``telesurg.sweep`` takes a sweep spec as a dict shaped like its TOML file:
# ``set`` applies to every run, and ``grid`` is the cartesian product of its
# axes, the last varying fastest. The axis ``delay`` sets both one-way delays
# to each value. The sweep runs in a temporary folder, removed once its table
# is read.

import matplotlib.pyplot as plt
import numpy as np

import telesurg
from telesurg.theory import STABILITY

delays = np.linspace(0.0, 0.4, 6)  # s, one way
gains = np.geomspace(10.0, 1000.0, 6)  # N m/rad
table = telesurg.sweep({
    "base": "paper",
    "set": {"controller": {"law": "pd"}, "simulation": {"duration": 5.0}},
    "grid": {
        "delay": {"keys": ["channel.forward_delay", "channel.backward_delay"], "values": delays.tolist()},
        "controller": {"pd": {"stiffness": gains.tolist()}},
    },
})


def column(name):
    return table[name].to_numpy(zero_copy_only=False).reshape(len(delays), len(gains))


rms = np.sqrt((column("sync_error.rms.0") ** 2 + column("sync_error.rms.1") ** 2) / 2)
diverged = column("status") != "ok"
when = column("diverged_time")
print(f"{table.num_rows} runs, {diverged.sum()} diverged:")
for i, j in zip(*np.nonzero(diverged)):
    print(f"  K = {gains[j]:6.1f} N m/rad, {delays[i]:.2f} s each way: diverged at t = {when[i, j]:.3f} s")

# %%
# The map
# -------
# Runs are in the sweep's order, so each column reshapes straight into the
# (delay, gain) grid, each cell printed with its value. Cells that diverged
# are red, crossed; the dashed line
# is margin = 1 of the analytic condition, computed by the same function
# ``summary.json`` and ``telesurg sweep-report`` use, over the configured
# damping. Left of it the condition holds; the sampled-data loop stays stable
# well beyond it (the condition is sufficient, not necessary). At K = 1000 the
# runs at 0.32 s and 0.4 s stay within the divergence bounds for the 5 s but
# swing by radians. The shipped sweep ``pd-stability-map`` draws the same map
# at 21 x 21, 441 runs of 5 s (``telesurg sweep pd-stability-map``).

ratio, step = gains[1] / gains[0], delays[1] - delays[0]
gain_edges = np.geomspace(gains[0] / np.sqrt(ratio), gains[-1] * np.sqrt(ratio), len(gains) + 1)
delay_edges = np.linspace(delays[0] - step / 2, delays[-1] + step / 2, len(delays) + 1)

fig, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
mesh = ax.pcolormesh(gain_edges, delay_edges, np.ma.masked_where(diverged, rms), norm="log", cmap="viridis")
fig.colorbar(mesh, ax=ax, label="RMS sync error over both joints (rad)")
ax.pcolormesh(gain_edges, delay_edges, np.ma.masked_where(~diverged, np.ones_like(rms)), cmap="Reds",
              vmin=0.0, vmax=1.2)
k_bad, t_bad = np.meshgrid(gains, delays)
ax.plot(k_bad[diverged], t_bad[diverged], "x", color="white", markersize=9, markeredgewidth=2,
        linestyle="none", label="diverged")
for i, j in zip(*np.nonzero(~diverged)):
    ax.text(gains[j], delays[i], f"{rms[i, j]:.2g}", ha="center", va="center", fontsize=7,
            color="white" if mesh.norm(rms[i, j]) < 0.6 else "black")

condition = STABILITY["pd"]
fine_k, fine_t = np.meshgrid(np.geomspace(gains[0], gains[-1], 200), np.linspace(delays[0], delays[-1], 200))
margin = condition.margin({"controller.pd.stiffness": fine_k, "controller.pd.damping": 20.0,
                           "channel.forward_delay": fine_t, "channel.backward_delay": fine_t})
ax.contour(fine_k, fine_t, np.log(np.minimum(margin, 1e12)), levels=[0.0], colors="white", linestyles="--",
           linewidths=1.5)
ax.plot([], [], "--", color="0.3", label=condition.label + ", B = 20 N m s/rad")

ax.set_xscale("log")
ax.set_xlabel("stiffness K (N m/rad)")
ax.set_ylabel("one-way delay T_f = T_b (s)")
ax.set_title("P+d on the paper's scenario, 5 s runs")
fig.legend(loc="outside lower center", ncols=2, fontsize=8, facecolor="0.85")

plt.show()
