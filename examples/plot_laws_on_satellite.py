"""
Eight control laws over a GEO satellite link
============================================

The paper's experiment with each of the eight joint-space laws
(``controller.law``: adaptive, pd, passive_pd, wave, tdpa, energy_tank,
four_channel, mmt) over the ``satellite`` channel preset: 300 ms each way,
normal jitter of 20 ms and Gilbert-Elliott bursty loss of about 4 %. The laws
run, three seeds each, through ``telesurg.run_many``, and a bar chart ranks
them by ``sync_rms``, the RMS sync error over both joints by which sweep
reports rank laws; then one run per law shows how its sync error evolves.
Every run is the full 20 s.
"""

# %%
# The runs
# --------
# ``telesurg.make_scenario`` builds and validates each scenario from the named
# ``paper`` scenario with keys set (``__`` stands for the dots of a key);
# ``telesurg.run_many`` runs them all on native threads and returns a pyarrow
# Table of their summaries, one row per run, in order.

import matplotlib.pyplot as plt
import numpy as np

import telesurg

LAWS = ["adaptive", "pd", "passive_pd", "wave", "tdpa", "energy_tank", "four_channel", "mmt"]
SEEDS = [0, 1, 2]

scenarios = [telesurg.make_scenario("paper", channel__preset="satellite", controller__law=law, channel__seed=seed)
             for law in LAWS for seed in SEEDS]
table = telesurg.run_many(scenarios)


def column(name):
    return table[name].to_numpy(zero_copy_only=False)


# sync_rms, as sweep reports compute it: sqrt((rms_1^2 + rms_2^2) / 2) over the two joints
sync_rms = np.sqrt((column("sync_error.rms.0") ** 2 + column("sync_error.rms.1") ** 2) / 2).reshape(len(LAWS),
                                                                                                     len(SEEDS))
status = column("status").reshape(len(LAWS), len(SEEDS))
lost = column("network.forward.lost").reshape(len(LAWS), len(SEEDS))[0]
sent = column("network.forward.sent").reshape(len(LAWS), len(SEEDS))[0]
print("forward packets lost per seed:", ", ".join(f"{a} of {b}" for a, b in zip(lost, sent)))
for law, values, states in zip(LAWS, sync_rms, status):
    print(f"{law:>13}: {', '.join(sorted(set(states)))}, RMS sync error {values.mean():.4f} rad "
          f"(seeds: {', '.join(f'{v:.4f}' for v in values)})")

# %%
# RMS sync error per law
# ----------------------
# Bars are the mean over the three seeds (each seed draws its own jitter and
# losses), dots the seeds. The four-channel law and the paper's adaptive law
# synchronise best; wave variables, whose error grows with the delay, worst.

order = np.argsort(sync_rms.mean(axis=1))
fig, ax = plt.subplots(figsize=(7.0, 3.8), layout="constrained")
ax.bar(np.arange(len(LAWS)), sync_rms.mean(axis=1)[order], color="#8fb3d9", label="mean over 3 seeds")
for i, k in enumerate(order):
    ax.plot(np.full(len(SEEDS), i), sync_rms[k], "o", color="#1f5fa8", markersize=4,
            label="one seed" if i == 0 else None)
ax.set_xticks(np.arange(len(LAWS)), [LAWS[k] for k in order], rotation=20)
ax.set_ylabel("RMS sync error over both joints (rad)")
ax.set_title("Eight laws over the satellite preset (300 ms each way, 20 s runs)")
ax.grid(axis="y", alpha=0.3)
ax.legend(loc="upper left")

# %%
# The sync error over time
# ------------------------
# ``run_many`` returns summaries only; ``telesurg.run`` returns a run's logged
# signals as well. One run per law (seed 0): ``sync_error`` is
# q_master(s) - q_slave(t), s the send step of the master sample the slave
# holds. The adaptive and four-channel laws drive it to zero; the P+d family
# settles with a constant offset: their coupling spring K (q_m - q_s) is what
# holds the slave against the tissue, so a steady force needs a steady error.

fig, axes = plt.subplots(4, 2, figsize=(7.0, 7.5), sharex=True, sharey=True, layout="constrained")
for ax, law in zip(axes.flat, LAWS):
    result = telesurg.run("paper", channel__preset="satellite", controller__law=law)
    ax.plot(result.t, result["sync_error"][:, 0], color="#1f5fa8", linewidth=1.0, label="joint 1")
    ax.plot(result.t, result["sync_error"][:, 1], color="#c8412d", linewidth=1.0, label="joint 2")
    ax.set_title(law, fontsize=9)
    ax.grid(alpha=0.3)
for ax in axes[:, 0]:
    ax.set_ylabel("sync error (rad)")
for ax in axes[-1]:
    ax.set_xlabel("time (s)")
axes[0, 0].legend(loc="upper right", fontsize=7)
fig.suptitle("Sync error per law over the satellite preset (seed 0)")

plt.show()
