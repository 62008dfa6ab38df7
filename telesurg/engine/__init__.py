"""The engines: one step composer, run compiled inside MuJoCo's ``mjcb_control`` or as Python.

- :mod:`~telesurg.engine.step`: the one step composer both engines run, in the order of
  docs/concepts/closed-loop.md;
- :mod:`~telesurg.engine.native` and :mod:`~telesurg.engine._callback`: the composer compiled with numba into
  the ``mjcb_control`` callback, its state in ``MjData.userdata``;
- :mod:`~telesurg.engine.python`: the composer as Python, the oracle, with :mod:`~telesurg.engine.hooks` for a
  user's components and :mod:`~telesurg.engine.objects` for their harnesses;
- :mod:`~telesurg.engine.components`: every model packed into the buffer; :mod:`~telesurg.engine.run`: a run
  over it; :mod:`~telesurg.engine.mjdata`: MuJoCo's struct offsets from its introspection;
  :mod:`~telesurg.engine.rows` and :mod:`~telesurg.engine.checks`: logged rows and divergence.
"""
