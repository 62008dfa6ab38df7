"""
Many runs as one table
======================

``telesurg.run_many`` runs a list of scenarios, on native threads, and returns
their summaries as one pyarrow Table, a row per run in the order given and a
column per summary.json metric, flattened (``sync_error.rms.0``,
``tissue.peak_force``, ``network.forward.lost``...). Here: the four laws of
MODELS.md section 1 (adaptive, pd, passive_pd, wave) at five constant delays
each way, 20 runs of the paper's full 20 s scenario; the table is printed and
one figure is drawn from its columns.
"""

# %%
# The runs
# --------
# Each scenario is the named ``paper`` scenario with keys set, validated by
# ``telesurg.make_scenario``.

import matplotlib.pyplot as plt
import numpy as np
import pyarrow as pa

import telesurg

LAWS = ["adaptive", "pd", "passive_pd", "wave"]
DELAYS = [0.05, 0.1, 0.2, 0.5, 1.0]  # s, each way (wave variables need a delay: no 0)

scenarios = [telesurg.make_scenario("paper", controller__law=law, channel__forward_delay=delay,
                                    channel__backward_delay=delay)
             for law in LAWS for delay in DELAYS]
table = telesurg.run_many(scenarios)
print(f"{table.num_rows} rows, {table.num_columns} columns; the first twelve:")
print(", ".join(table.column_names[:12]), "...")

# %%
# The table
# ---------
# The summaries hold the law (``controller.law``) but not the delay the run
# was given, so a column of it is appended from the list the scenarios were
# made from; then a few columns are shown, with pandas when it is installed
# and as the pyarrow Table otherwise (which prints its schema and the first
# and last values of each column), followed by its rows.

table = table.append_column("delay", pa.array([delay for law in LAWS for delay in DELAYS]))
shown = table.select(["controller.law", "delay", "status", "sync_error.rms.0", "sync_error.rms.1",
                      "tissue.peak_force", "sync_error.settling_time"])
try:
    import pandas  # noqa: F401
except ImportError:
    print(shown)
    print()
    print(" | ".join(shown.column_names))
    for row in shown.to_pylist():
        print(" | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row.values()))
else:
    print(shown.to_pandas().to_string())

# %%
# A figure from the columns
# -------------------------
# Columns come out as numpy arrays; the runs are in the order of the list, the
# delay varying fastest, so each column reshapes into (law, delay). Every run
# finishes (status ok) up to 1 s each way; the adaptive law synchronises best
# at every delay, and wave variables degrade most as the delay grows.

rms = np.sqrt((table["sync_error.rms.0"].to_numpy() ** 2 + table["sync_error.rms.1"].to_numpy() ** 2) / 2)
rms = rms.reshape(len(LAWS), len(DELAYS))
fig, ax = plt.subplots(figsize=(7.0, 4.2), layout="constrained")
for law, values in zip(LAWS, rms):
    ax.plot(DELAYS, values, "o-", label=law)
ax.set_xscale("log")
ax.set_xticks(DELAYS, [f"{d:g}" for d in DELAYS])
ax.set_xlabel("one-way delay T_f = T_b (s)")
ax.set_ylabel("RMS sync error over both joints (rad)")
ax.set_title("Four laws against the delay, the paper's scenario (20 s runs)")
ax.grid(alpha=0.3)
ax.legend(loc="upper left")

plt.show()
