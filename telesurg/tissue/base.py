"""What every tissue model provides (one per file in this folder).

- ``NAME`` (its ``tissue.model`` name) and ``CODE`` (its number in the native dispatch);
- ``Config``: the frozen dataclass of its ``[tissue.<name>]`` table (None for
  Kelvin-Boltzmann, whose keys are the paper's, at the top of ``[tissue]``);
- ``pack(config, tissue, dt) -> Packed``: parameters, and the initial state of ONE axis;
- the kernel ``force(P, p, S, s, delta, rate, a) -> F`` (N): the force for this
  step's deformation delta (m), its rate (m/s) and the active force a (N); it
  advances the model's state by one step.

Contact (telesurg.tissue.contact) decides what delta is and what is applied.
"""

from __future__ import annotations

from telesurg.kernel import Packed

__all__ = ["Packed"]
