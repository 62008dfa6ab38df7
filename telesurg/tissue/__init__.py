"""Tissue models (``tissue.model``, MODELS.md section 3): one file per model, registered here by name.

Each is written in the kernel form (telesurg.kernel), so both engines run it;
:mod:`telesurg.tissue.contact` maps the slave tip to each model's deformation.
A user's own tissue is ``tissue.model = "package.module:ClassName"`` (python
engine only): see README "A component of your own".
"""

from __future__ import annotations

from telesurg.kernel import check_codes
from telesurg.tissue import elastic, fractional, hunt_crossley, kelvin_boltzmann, kelvin_voigt, maxwell

TISSUES = {m.NAME: m for m in (elastic, kelvin_voigt, kelvin_boltzmann, maxwell, hunt_crossley, fractional)}
check_codes("tissue.model", TISSUES)
