"""
Bursty packet loss: the Gilbert-Elliott channel
===============================================

A forward channel with Gilbert-Elliott loss (``channel.loss =
"gilbert_elliott"``): a two-state chain over packets, Good and Bad, that moves
before every packet, Good to Bad with p = 0.02 and Bad to Good with r = 0.2,
and loses every packet sent in Bad and none in Good. The channel's per-packet
plan, drawn before the run by the package's network code, shows which packets
are lost; a run of the paper's scenario over that channel (20 s, one packet a
step, 0.1 s each way) shows the age of the sample the slave holds, which grows
through each burst. The measured loss rate and mean burst length are set
against the chain's closed forms.
"""

# %%
# The channel's plan
# ------------------
# ``telesurg.network.plan.plan_direction`` lays out a direction as the loop
# runs it: its parameters and, drawn from ``channel.seed`` by
# ``telesurg.network.draws``, one entry per packet, the jitter J (s) of a
# delivered packet or NaN for a lost one.

import matplotlib.pyplot as plt
import numpy as np

import telesurg
from telesurg.network.draws import packet_draws
from telesurg.network.plan import plan_direction

P_GOOD_TO_BAD, R_BAD_TO_GOOD = 0.02, 0.2
scenario = telesurg.make_scenario("paper", overrides={
    "channel.loss": "gilbert_elliott", "channel.ge_good_to_bad": P_GOOD_TO_BAD,
    "channel.ge_bad_to_good": R_BAD_TO_GOOD, "channel.ge_loss_good": 0.0, "channel.ge_loss_bad": 1.0,
    "simulation.log_rate": 1000.0,  # log every step, to see each packet's effect on the held sample's age
})
plan = plan_direction(scenario, "forward", 0)
lost = np.isnan(plan.draws)
dt = scenario.simulation.timestep
send_times = np.arange(lost.size) * dt  # one packet a step
print(f"{lost.size} forward packets planned, {lost.sum()} lost")

# %%
# Measured against the closed form
# --------------------------------
# With loss probability 0 in Good and 1 in Bad, a packet is lost exactly when
# the chain is in Bad: the stationary loss rate is p / (p + r) and a burst of
# losses lasts a geometric number of packets with mean 1 / r. Bursts are the
# runs of consecutive lost packets. The run's 20,001 packets hold only a few
# hundred bursts, and bursty losses average slowly, so the same seed's stream
# is also drawn for a million packets with ``packet_draws``, the function the
# plan calls.


def bursts_of(lost):
    """The length (packets) of each run of consecutive lost packets."""
    edges = np.diff(np.concatenate(([0], lost.astype(np.int8), [0])))
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


bursts = bursts_of(lost)
long_run = np.isnan(packet_draws(scenario.channel, "forward", 1_000_000))
print(f"closed form: loss rate p / (p + r) = {P_GOOD_TO_BAD / (P_GOOD_TO_BAD + R_BAD_TO_GOOD):.4f}, "
      f"mean burst 1 / r = {1.0 / R_BAD_TO_GOOD:.2f} packets")
for label, flags in (("this run's 20,001 packets", lost), ("1,000,000 packets", long_run)):
    found = bursts_of(flags)
    print(f"measured over {label}: loss rate {flags.mean():.4f}, mean burst {found.mean():.2f} packets "
          f"({found.size} bursts)")

# %%
# The run over that channel
# -------------------------
# The loop draws the same plan from the same seed, so the summary counts the
# same losses. The slave holds the newest sample that has arrived: between
# bursts it is 0.1 s old, and each lost packet leaves the last one held a
# step longer. Each spike of age comes 0.1 s after its burst was sent, when
# its packets would have arrived.

result = telesurg.run(scenario)
network = result.summary["network"]["forward"]
print(f"run: {network['sent']} sent, {network['lost']} lost, mean age {network['mean_age'] * 1e3:.2f} ms, "
      f"max age {network['max_age'] * 1e3:.0f} ms")

window = (2.0, 3.0)  # s, the stretch drawn
shown = (send_times >= window[0]) & (send_times < window[1])
logged = (result.t >= window[0]) & (result.t < window[1])
fig, axes = plt.subplots(3, 1, figsize=(7.0, 6.4), layout="constrained",
                         gridspec_kw={"height_ratios": [0.6, 1.4, 1.4]})
raster, ages, lengths = axes
raster.eventplot(send_times[shown & lost], lineoffsets=0.5, linelengths=1.0, color="#7a1fa2", linewidths=0.8)
raster.set_xlim(window)
raster.set_yticks([])
raster.set_xlabel("send time (s)")
raster.set_title(f"Lost packets, {window[0]:g}-{window[1]:g} s (a tick per lost packet, one packet a step)",
                 fontsize=9)

ages.plot(result.t[logged], result["forward_age"][logged] * 1e3, color="#1f5fa8", linewidth=1.0,
          drawstyle="steps-post", label="age of the sample the slave holds")
ages.axhline(scenario.channel.forward_delay * 1e3, color="0.4", linestyle="--", linewidth=0.8,
             label="base delay 100 ms")
ages.set_xlim(window)
ages.set_xlabel("time (s)")
ages.set_ylabel("held sample age (ms)")
ages.legend(loc="upper right", fontsize=8)
ages.grid(alpha=0.3)

k = np.arange(1, bursts.max() + 1)
lengths.bar(k, np.bincount(bursts, minlength=k.size + 1)[1:] / bursts.size, color="#c9a3e0",
            label=f"measured, {bursts.size} bursts")
lengths.plot(k, R_BAD_TO_GOOD * (1.0 - R_BAD_TO_GOOD) ** (k - 1), "o-", color="#7a1fa2", markersize=3,
             label="geometric, r (1 - r)^(k - 1)")
lengths.set_xlabel("burst length k (packets)")
lengths.set_ylabel("share of bursts (fraction)")
lengths.legend(loc="upper right", fontsize=8)
lengths.grid(alpha=0.3)
fig.suptitle(f"Gilbert-Elliott loss, p = {P_GOOD_TO_BAD:g}, r = {R_BAD_TO_GOOD:g}, 20 s at 1 ms a packet")

plt.show()
