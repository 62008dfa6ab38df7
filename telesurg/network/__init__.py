"""The network between master and slave (``[channel]``, MODELS.md section 2).

- :mod:`~telesurg.network.channel`: the packet rules (send, delay, keep-latest, playout), in kernel form;
- :mod:`~telesurg.network.draws`: per-packet jitter and loss, drawn before the run from ``channel.seed``;
- :mod:`~telesurg.network.config`: the keys, the presets and trace files;
- :mod:`~telesurg.network.plan`: a direction's kernel parameters and state.

A user's own network is ``channel.model = "package.module:ClassName"`` (python
engine only): see docs/tutorials/own-law.md.
"""
