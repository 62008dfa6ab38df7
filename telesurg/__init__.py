"""telesurg: a MuJoCo testbed for bilateral tele-surgery over a delayed network.

The Python API (telesurg.api), imported on first use so that ``import telesurg`` stays light:

- ``telesurg.run(scenario, **overrides) -> Result``: a summary dict and the logged signals as arrays;
- ``telesurg.run_many(scenarios, jobs=None) -> pyarrow.Table`` of summaries;
- ``telesurg.sweep(spec, out=None) -> pyarrow.Table`` of a sweep's results;
- ``telesurg.make_scenario(name, **overrides) -> Scenario``, validated.
"""

from telesurg._version import __version__ as __version__  # the package version, re-exported

_API = ("run", "run_many", "make_scenario", "Result")


def __getattr__(name: str):
    if name in _API:
        from telesurg import api

        return getattr(api, name)
    if name == "sweep":  # the subpackage, callable as telesurg.api.sweep
        import importlib

        return importlib.import_module("telesurg.sweep")
    raise AttributeError(f"module 'telesurg' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API, "sweep"])
