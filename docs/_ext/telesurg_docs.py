"""Pages of the site generated from the code, so that they cannot drift from it.

At ``builder-inited`` this writes, under ``docs/reference/generated/`` (not committed):

- ``scenario-keys.md``: every scenario key, one table per section, from the config classes' field
  declarations (:func:`telesurg.scenario.reference_rows`: key, type, default, unit, allowed values, doc);
- ``model-index.md``: every registered model of every family, with its anchor in ``docs/MODELS.md``
  and the module that implements it;
- ``named-scenarios.md`` and ``named-sweeps.md``: the shipped scenarios and sweep specs, from their files.

A registered model without an anchor ``<a id="KIND-NAME">`` in MODELS.md, or a key without a doc string,
is a Sphinx warning, so ``sphinx-build -W`` fails on it.
"""

from __future__ import annotations

import re
from pathlib import Path

from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def scenario_keys() -> tuple[str, list[str]]:
    """The scenario reference as Markdown, one table per section; and the keys with no doc string."""
    from telesurg.scenario import reference_rows

    rows = reference_rows()
    undocumented = [f"{r.section}.{r.key}" for r in rows if not r.doc.strip()]
    out: list[str] = []
    section = None
    for r in rows:
        if r.section != section:
            section = r.section
            out += ["", f"## `[{section}]`", "", "| key | type | default | unit | allowed | meaning |",
                    "|---|---|---|---|---|---|"]
        out.append(f"| `{r.section}.{r.key}` | {_cell(r.type)} | `{_cell(r.default)}` | {_cell(r.unit)} | "
                   f"{_cell(r.bounds)} | {_cell(r.doc)} |")
    return "\n".join(out).lstrip() + "\n", undocumented


def registered_models() -> list[tuple[str, str, str, str]]:
    """(kind, name, anchor, module) for every model a scenario can name."""
    from typing import get_args, get_type_hints

    from telesurg.control import LAWS, TASK_LAWS
    from telesurg.motion import MOTIONS
    from telesurg.network.config import PRESETS, ChannelConfig
    from telesurg.operator import INTENTS
    from telesurg.tissue import TISSUES

    def module_of(registry, name):
        entry = registry[name]
        return getattr(entry, "__name__", None) or getattr(entry, "module", None) or type(entry).__module__

    rows = []
    for name in sorted(LAWS, key=lambda n: (n in TASK_LAWS, list(LAWS).index(n))):
        kind = "controller.law (task space)" if name in TASK_LAWS else "controller.law (joint space)"
        rows.append((kind, name, f"law-{name}", module_of(LAWS, name)))
    for name in TISSUES:
        rows.append(("tissue.model", name, f"tissue-{name}", module_of(TISSUES, name)))
    for name in MOTIONS:
        rows.append(("tissue.motion", name, f"motion-{name}", module_of(MOTIONS, name)))
    for name in INTENTS:
        rows.append(("operator.intent", name, f"intent-{name}", module_of(INTENTS, name)))
    hints = get_type_hints(ChannelConfig)
    for name in get_args(hints["loss"]):
        rows.append(("channel.loss", name, "network-loss", "telesurg.network.draws"))
    for name in get_args(hints["jitter"]):
        rows.append(("channel.jitter", name, "network-jitter", "telesurg.network.draws"))
    for name in PRESETS:
        rows.append(("channel.preset", name, "network-presets", "telesurg.network.config"))
    return [(k, n, a.replace("_", "-"), m) for k, n, a, m in rows]


def model_index(models_md: str) -> tuple[str, list[str]]:
    """The model index as Markdown; and the anchors MODELS.md lacks."""
    anchors = set(re.findall(r'<a id="([^"]+)"></a>', models_md))
    headings = {_slug(h) for h in re.findall(r"^#{1,4} (.+)$", models_md, flags=re.M)}
    missing = []
    lines = ["| key | model | specified in | implemented in |", "|---|---|---|---|"]
    for kind, name, anchor, module in registered_models():
        if anchor not in anchors and anchor not in headings:
            missing.append(f"{kind} = {name!r} (anchor {anchor!r})")
        lines.append(f"| `{kind}` | `{name}` | [MODELS.md](../MODELS.md#{anchor}) | "
                     f"{{py:mod}}`{module}` |")
    return "\n".join(lines) + "\n", missing


def _slug(heading: str) -> str:
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def named_scenarios() -> str:
    """The shipped scenarios, one row each: name, what it is, its source."""
    from telesurg.library import named_scenarios as shipped

    lines = ["| name | what | source |", "|---|---|---|"]
    for n in shipped():
        lines.append(f"| `{n.name}` | {_cell(n.what)} | {_cell(n.source)} |")
    return "\n".join(lines) + "\n"


def named_sweeps() -> str:
    """The shipped sweep specs, one row each: name and its first comment line."""
    from telesurg.library import scenarios_dir

    lines = ["| name | what |", "|---|---|"]
    for path in sorted((scenarios_dir() / "sweeps").glob("*.toml")):
        first = next((ln.lstrip("# ").strip() for ln in path.read_text().splitlines() if ln.startswith("#")), "")
        lines.append(f"| `{path.stem}` | {_cell(first)} |")
    return "\n".join(lines) + "\n"


def _write_if_changed(path: Path, text: str) -> None:
    """Write only a changed page, so an incremental build re-reads only what changed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def generate(app: Sphinx) -> None:
    """Write the generated pages; warn on an undocumented key or a model with no anchor."""
    docs = Path(app.srcdir)
    out = docs / "reference" / "generated"
    keys, undocumented = scenario_keys()
    _write_if_changed(out / "scenario-keys.md", keys)
    for key in undocumented:
        logger.warning(f"scenario key {key} has no doc string (telesurg.config.spec(doc=...))")
    index, missing = model_index((docs / "MODELS.md").read_text())
    _write_if_changed(out / "model-index.md", index)
    for what in missing:
        logger.warning(f"docs/MODELS.md has no anchor for {what}")
    _write_if_changed(out / "named-scenarios.md", named_scenarios())
    _write_if_changed(out / "named-sweeps.md", named_sweeps())


def register_html_anchors(app: Sphinx, doctree) -> None:
    """Make each ``<a id="X"></a>`` of a Markdown page a target MyST links can name (``MODELS.md#X``).

    The spec pages keep plain HTML anchors, which GitHub shows as nothing; MyST knows only its heading
    slugs, so the anchors are added to them here. The HTML output already carries the ids.
    """
    from docutils import nodes

    slugs = app.env.metadata[app.env.docname].setdefault("myst_slugs", {})
    for node in doctree.findall(nodes.raw):
        for anchor in re.findall(r'<a id="([^"]+)">', node.astext()):
            slugs.setdefault(anchor, (node.line or 0, anchor, anchor))


def setup(app: Sphinx) -> dict:
    app.connect("builder-inited", generate)
    app.connect("doctree-read", register_html_anchors)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
