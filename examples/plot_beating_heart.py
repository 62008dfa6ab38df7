"""
Palpating a beating heart
=========================

The named scenario ``beating-heart-palpation`` (12 s, run whole): P+d over a
hospital LAN, the surgeon's hand lowering the tool onto a Hunt-Crossley heart
wall in unilateral contact, beating at 72 bpm and breathing at 15 breaths a
minute (``tissue.motion = "cardiac"``), pressing about 5 mm in, holding, and
withdrawing. The figure shows the heart surface's height and the slave tool
tip's, and the contact force's magnitude ``|F_e|`` against the task's 2 N
force limit.
"""

# %%
# Run the scenario
# ----------------
# The tissue surface rests 4 mm below the tip's start and moves by
# ``surface_amplitude`` w(t), w the heartbeat and respiration harmonics. In
# unilateral contact the run logs the ``penetration``, surface minus tip
# height (negative out of contact), so the surface's height is the tip's plus
# the penetration.

import matplotlib.pyplot as plt
import numpy as np

import telesurg

result = telesurg.run("beating-heart-palpation")
t = result.t
tip = result["slave.tip"][:, 1]  # m, the tip's height (planar2: horizontal, vertical)
surface = tip + result["penetration"]
force = np.linalg.norm(result["tissue_force"], axis=1)  # N, |F_e|
limit = result.scenario.metrics.force_limit
tissue = result.summary["tissue"]
print(f"peak |F_e| {tissue['peak_force']:.2f} N, {tissue['time_above_limit']:.3f} s above the {limit:g} N limit, "
      f"peak penetration {tissue['peak_penetration'] * 1e3:.1f} mm, {tissue['contact_losses']} contact losses")
contact = result["in_contact"] > 0
edges = np.flatnonzero(np.diff(contact.astype(int)))
starts, ends = t[edges + 1][contact[edges + 1]], t[edges + 1][~contact[edges + 1]]
print("in contact:", ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in zip(starts, ends)))

# %%
# Surface, tip and contact force
# ------------------------------
# Heights are from the tip's start. A heartbeat touches the waiting tool
# once before the hand moves; the hand lowers it from 1 s to 3 s, it stays in
# contact (shaded) through the hold, and lifts off as the hand withdraws from
# 9 s. The heartbeat's peaks push the force over the limit while the hand
# holds still.

fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 5.2), sharex=True, layout="constrained")
top.plot(t, (surface - tip[0]) * 1e3, color="#b8860b", label="heart surface")
top.plot(t, (tip - tip[0]) * 1e3, color="#c8412d", label="slave tool tip")
top.fill_between(t, (tip - tip[0]) * 1e3, (surface - tip[0]) * 1e3, where=contact, color="#c8412d", alpha=0.15,
                 linewidth=0, label="penetration, in contact")
top.set_ylabel("height from the tip's start (mm)")
top.set_ylim(top=5.0)  # room for the legend
top.legend(loc="upper center", ncols=3, fontsize=8)
top.grid(alpha=0.3)

bottom.plot(t, force, color="#c8412d", label="$|F_e|$")
bottom.axhline(limit, color="#b8860b", linestyle="--", label=f"force limit {limit:g} N")
bottom.fill_between(t, limit, force, where=force > limit, color="#c8412d", alpha=0.25, linewidth=0,
                    label="above the limit")
bottom.set_xlabel("time (s)")
bottom.set_ylabel("contact force (N)")
bottom.legend(loc="upper right", fontsize=8)
bottom.grid(alpha=0.3)
fig.suptitle("Beating-heart palpation: P+d over a LAN, Hunt-Crossley tissue")

plt.show()
