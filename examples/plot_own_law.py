"""
Your own law in 30 lines
========================

A bilateral control law written as a plain Python class and run by the python
engine (``simulation.engine = "python"``) on the paper's scenario, shortened
to 8 s (the paper runs 20 s; the python engine steps some 20 times slower than
the native one). The class is P+d with gravity compensation plus integral
action on the coupling error. With the integral gain at zero it is the
built-in ``pd`` law, and its run matches the built-in one bit for bit; with
the integral on, it removes the steady sync error that P+d keeps while the
slave presses on the tissue, and one figure compares the two.
"""

# %%
# The law
# -------
# A controller is constructed once per side as ``Class(params, context)``:
# ``params`` is the scenario's ``[controller.custom]`` table as a dict, and
# ``context`` tells the side its timestep and what it may know of its own arm
# (``context.side``). Each physics step the loop calls
# ``message(q, dq, received)``, what this side sends (up to 2 n floats), then
# ``torque(q, dq, received)``, its n joint torques; ``received[0:2n]`` is the
# other side's message as the channel holds it, delayed. Gravity is
# compensated with the package's own planar-arm model,
# ``telesurg.dynamics.gravity_terms``, at the controller's estimate
# theta_hat0, as the built-in law does by default.

import sys
import types

import matplotlib.pyplot as plt
import numpy as np

import telesurg
from telesurg.dynamics import gravity_terms


class IntegralPD:
    """tau = G(q) + K e + K_i sum(e dt) - B q', e = q_other(held) - q, per joint; the message is q."""

    def __init__(self, params, context):
        side = context.side
        self.n, self.dt = side.n, context.timestep
        self.stiffness = float(params.get("stiffness", 100.0))  # K, N m/rad
        self.damping = float(params.get("damping", 20.0))  # B, N m s/rad
        self.integral_gain = float(params.get("integral_gain", 0.0))  # K_i, N m/(rad s)
        self.integral = [0.0] * self.n  # rad s, the error summed over the steps so far
        self.theta = side.theta_hat0  # the arm's parameters as the controller estimates them
        self.g_over_l1 = side.g_over_l1

    def message(self, q, dq, received):
        return tuple(q)

    def torque(self, q, dq, received):
        gravity = gravity_terms(q[0], q[1], self.theta[1], self.theta[2], self.g_over_l1)
        tau = []
        for j in range(self.n):
            error = received[j] - q[j]
            tau.append(gravity[j] + self.stiffness * error + self.integral_gain * self.integral[j]
                       - self.damping * dq[j])
            self.integral[j] += self.dt * error  # advanced once per step: torque is called once a step
        return tuple(tau)


# %%
# Making it importable
# --------------------
# ``controller.law`` names a class by its import path, ``"module:Class"``,
# which telesurg imports with ``importlib``: in a project of your own the
# class sits in a module on the Python path. Here it is defined in this
# script, so the script registers it as a module named ``my_laws``.

my_laws = types.ModuleType("my_laws")
my_laws.IntegralPD = IntegralPD
sys.modules["my_laws"] = my_laws

# %%
# Three runs
# ----------
# The built-in ``pd`` law on the native engine, then the class twice on the
# python engine, its gains in ``controller.custom``: with K_i = 0 (it must
# match the built-in law) and with K_i = 200 N m/(rad s).

common = {"simulation.duration": 8.0}
own = {**common, "simulation.engine": "python", "controller.law": "my_laws:IntegralPD"}

builtin = telesurg.run("paper", overrides={**common, "controller.law": "pd"})
as_pd = telesurg.run("paper", overrides={**own, "controller.custom": {"integral_gain": 0.0}})
integral = telesurg.run("paper", overrides={**own, "controller.custom": {"integral_gain": 200.0}})

difference = np.abs(as_pd["sync_error"] - builtin["sync_error"]).max()
print(f"IntegralPD with K_i = 0 against the built-in pd law: largest sync error difference {difference:g} rad")
for name, run in (("built-in pd", builtin), ("IntegralPD, K_i = 0", as_pd), ("IntegralPD, K_i = 200", integral)):
    error = run.summary["sync_error"]
    print(f"{name:>21}: {run.summary['engine']} engine, {run.status}, wall {run.summary['wall_seconds']:.2f} s; "
          f"RMS sync error {error['rms'][0]:.4f}, {error['rms'][1]:.4f} rad; "
          f"final {error['final'][0]:+.4f}, {error['final'][1]:+.4f} rad")

# %%
# Sync error of the two laws
# --------------------------
# P+d holds the slave against the tissue with its coupling spring, so a
# steady force needs a steady error K e; the integral takes that force over
# and the error decays to zero. Integral action on a delayed error comes with
# no passivity guarantee: try longer delays or larger K_i.

fig, axes = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True, layout="constrained")
for j, ax in enumerate(axes):
    ax.plot(builtin.t, builtin["sync_error"][:, j], color="#1f5fa8", label="built-in pd (native engine)")
    ax.plot(integral.t, integral["sync_error"][:, j], color="#c8412d", linestyle="--",
            label="IntegralPD, K_i = 200 N m/(rad s) (python engine)")
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    ax.set_ylabel(f"joint {j + 1} sync error (rad)")
    ax.grid(alpha=0.3)
axes[0].legend(loc="upper right", fontsize=8)
axes[-1].set_xlabel("time (s)")
fig.suptitle("A law of your own against the built-in P+d, 0.1 s each way")

plt.show()
