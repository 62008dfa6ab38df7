"""
Six tissue models under one indentation
=======================================

The six tissue models of ``tissue.model`` (elastic, kelvin_voigt,
kelvin_boltzmann, maxwell, hunt_crossley, fractional), each with its default
parameters, driven by the same prescribed sinusoidal indentation: 0 to 10 mm
and back at 1 Hz for 3 s. The forces are computed by the package's own model
kernels, stepped at the simulation's 1 ms timestep exactly as the loop steps
them, with no arm and no MuJoCo. Force against penetration over the last cycle
shows each model's hysteresis loop; the loop's area is the energy the model
dissipates per cycle.
"""

# %%
# Step each model's kernel
# ------------------------
# ``telesurg.tissue.TISSUES`` maps each model's name to its module. A module's
# ``pack(config, tissue, dt)`` turns the scenario's ``[tissue]`` table into its
# parameters P and initial state S, and ``force(P, 0, S, 0, delta, rate, a)``
# returns the force (N) for this step's penetration delta (m), its rate (m/s)
# and the active force a, advancing S by one step. Here a = 0: no heartbeat.

import matplotlib.pyplot as plt
import numpy as np

import telesurg
from telesurg.tissue import TISSUES

DEPTH, FREQUENCY, DURATION = 0.010, 1.0, 3.0  # m, Hz, s
omega = 2.0 * np.pi * FREQUENCY

forces = {}
for name, model in TISSUES.items():
    scenario = telesurg.make_scenario("paper", tissue__model=name)
    tissue, dt = scenario.tissue, scenario.simulation.timestep
    t = np.arange(round(DURATION / dt) + 1) * dt
    delta = DEPTH * (1.0 - np.cos(omega * t)) / 2.0  # m, the prescribed penetration
    rate = DEPTH * omega * np.sin(omega * t) / 2.0  # m/s, its exact derivative
    params, state = model.pack(tissue.model_config(), tissue, dt)
    params, state = list(params), list(state)  # the buffers, as the python engine passes them
    forces[name] = np.array([model.force(params, 0, state, 0, d, v, 0.0) for d, v in zip(delta, rate)])

# %%
# Hysteresis loops
# ----------------
# The last 1 s cycle, after the fractional model's 2 s memory has filled and
# the stateful models have forgotten their start. The elastic spring and
# Hunt-Crossley's power law (its damping scaled by delta^n) load and unload
# almost along one curve; the parallel damper of Kelvin-Voigt opens a wide
# loop; Maxwell, a fluid, keeps no static force and swings below zero. In
# unilateral contact the loop clamps every model's force at >= 0 (the tissue
# never pulls); the curves here are the models' own output.

last = t >= DURATION - 1.0 / FREQUENCY
fig, ax = plt.subplots(figsize=(7.0, 4.6), layout="constrained")
for name, force in forces.items():
    ax.plot(delta[last] * 1e3, force[last], label=name)
ax.axhline(0.0, color="0.4", linewidth=0.8)
ax.set_xlabel("penetration delta (mm)")
ax.set_ylabel("tissue force F (N)")
ax.set_title("Force against penetration, last cycle of a 1 Hz, 10 mm indentation")
ax.grid(alpha=0.3)
ax.legend(loc="upper left")

print("energy dissipated per cycle (the loop's area):")
for name, force in forces.items():
    work = np.sum(0.5 * (force[last][1:] + force[last][:-1]) * np.diff(delta[last]))  # J, the integral of F d(delta)
    print(f"  {name:>16}: {work * 1e3:7.2f} mJ, peak force {force[last].max():.2f} N")

# %%
# The same forces over time
# -------------------------
# The whole 3 s: Maxwell and Kelvin-Boltzmann settle into their cycle within
# a fraction of a second (relaxation times 0.31 s and 0.06 s); the fractional
# model's peak still falls from cycle to cycle, its derivative weighing the
# whole history in its 2 s window.

fig, ax = plt.subplots(figsize=(7.0, 3.8), layout="constrained")
for name, force in forces.items():
    ax.plot(t, force, linewidth=1.1, label=name)
ax.set_xlabel("time (s)")
ax.set_ylabel("tissue force F (N)")
ax.set_title("Tissue force over time under the same indentation")
ax.grid(alpha=0.3)
fig.legend(loc="outside right upper", fontsize=8)

plt.show()
