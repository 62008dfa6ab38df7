"""Sweeps: a spec of scenario keys expanded into runs, run on every core or on Ray, tabulated and drawn.

- :mod:`~telesurg.sweep.spec`: the TOML spec and its expansion (grid, random, repeats), validated;
- :mod:`~telesurg.sweep.run`: running it, resumably (Parquet parts, tables, kept logs);
- :mod:`~telesurg.sweep.table`: one row per run (Parquet and CSV);
- :mod:`~telesurg.sweep.report`: stability maps, line and box plots, the league table of laws.
"""

import sys
import types

from telesurg.sweep.run import SweepOutcome, run_sweep
from telesurg.sweep.spec import Sweep, SweepError, load_sweep

__all__ = ["Sweep", "SweepError", "SweepOutcome", "load_sweep", "run_sweep"]


class _CallableSweep(types.ModuleType):
    """``telesurg.sweep(spec, out=None, ...)`` is telesurg.api.sweep; the package is still the package."""

    def __call__(self, spec, out=None, **options):
        from telesurg.sweep.run import sweep_table

        return sweep_table(spec, out, **options)


sys.modules[__name__].__class__ = _CallableSweep
