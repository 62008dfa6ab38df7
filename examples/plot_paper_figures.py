"""
The paper's Figs. 4 and 8
=========================

One run of the paper's Section 5 experiment (the named scenario ``paper``: the
adaptive law, a constant 0.1 s delay each way, the attached Kelvin-Boltzmann
tissue, 20 s simulated), drawn as the paper's Fig. 4, the master's and the
slave's joint positions, and Fig. 8, the operator's force on the master and the
environment's force at the slave. ``telesurg.run`` returns the run's logged
signals as arrays, so no file is written.
"""

# %%
# Run the paper's scenario
# ------------------------
# ``telesurg.run("paper")`` runs the whole 20 s in memory. ``result.t`` holds
# the logged times (100 Hz), and ``result["master.q"]`` and the other logged
# signals are arrays with time along axis 0.

import matplotlib.pyplot as plt

import telesurg

result = telesurg.run("paper")
t = result.t
sync = result.summary["sync_error"]
print(f"status: {result.status}, {result.summary['steps']} steps")
print("RMS sync error per joint (rad):", ", ".join(f"{v:.4f}" for v in sync["rms"]))
print(f"settling time to 1% of the initial error: {sync['settling_time']} s")

# %%
# Fig. 4: joint positions
# -----------------------
# The master (solid) and the slave (dashed) start 0.5 rad and 0.3 rad apart
# and synchronise through the delayed coupling; the slave follows the master
# 0.1 s late.

master, slave = result["master.q"], result["slave.q"]
fig, axes = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True, layout="constrained")
for j, ax in enumerate(axes):
    ax.plot(t, master[:, j], color="#1f5fa8", label=f"master $q_{j + 1}$")
    ax.plot(t, slave[:, j], color="#c8412d", linestyle="--", label=f"slave $q_{j + 1}$")
    ax.set_ylabel(f"joint {j + 1} (rad)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
axes[-1].set_xlabel("time (s)")
fig.suptitle("Fig. 4: master and slave joint positions")

# %%
# Fig. 8: operator and environment forces
# ---------------------------------------
# ``operator_force`` is F_h, the operator's force on the master tip;
# ``tissue_force`` is F_e, the force the slave tip applies to the tissue
# (NOTES.md's convention: the tissue pushes back on the slave with -F_e). Both
# are Cartesian, horizontal then vertical.

operator, tissue = result["operator_force"], result["tissue_force"]
fig, axes = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True, layout="constrained")
for j, (ax, axis) in enumerate(zip(axes, ("horizontal", "vertical"))):
    ax.plot(t, operator[:, j], color="#1f5fa8", label=f"$f_{{h{j + 1}}}$, operator on the master")
    ax.plot(t, tissue[:, j], color="#c8412d", linestyle="--", label=f"$f_{{c{j + 1}}}$, slave on the tissue")
    ax.set_ylabel(f"{axis} force (N)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
axes[-1].set_xlabel("time (s)")
fig.suptitle("Fig. 8: operator and environment forces")

plt.show()
