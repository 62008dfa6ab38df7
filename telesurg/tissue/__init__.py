"""Tissue models (``tissue.model``, MODELS.md section 3): one file per model, registered here by name.

Each is written in the kernel form (telesurg.kernel), so both engines run it;
:mod:`telesurg.tissue.contact` maps the slave tip to each model's deformation.
A user's own tissue is ``tissue.model = "package.module:ClassName"`` (python
engine only): see docs/tutorials/own-law.md.
"""

from __future__ import annotations

from telesurg.kernel import check_codes, discover

#: Every model file of this folder (one per model: NAME, CODE, Config, pack, force), by name.
TISSUES = discover(__name__, __path__, ("force", "pack", "Config"), infrastructure=("base", "contact"))
check_codes("tissue.model", TISSUES)
