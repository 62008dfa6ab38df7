"""The documentation site: built from a clean tree with ``sphinx-build -W`` (a warning fails it), its
gallery executed, its generated references complete, and no broken internal link.

The references are generated from the code, so these tests fail when a scenario key lands without a doc
string, or a registered model lands without its anchor in docs/MODELS.md.
"""

from __future__ import annotations

import functools
import http.server
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import telesurg_docs  # noqa: E402

from telesurg.scenario import reference_rows  # noqa: E402

EXAMPLES = sorted((ROOT / "examples").glob("plot_*.py"))


def test_every_scenario_key_has_a_doc_a_type_and_a_row_on_the_reference_page():
    rows = reference_rows()
    undocumented = [f"{r.section}.{r.key}" for r in rows if not r.doc.strip()]
    assert not undocumented, f"scenario keys with no doc string (telesurg.config.spec(doc=...)): {undocumented}"
    untyped = [f"{r.section}.{r.key}: {r.type}" for r in rows if not r.type or "[" in r.type or "typing" in r.type]
    assert not untyped, untyped
    page, missing = telesurg_docs.scenario_keys()
    assert missing == []
    listed = re.findall(r"^\| `([^`]+)` \|", page, flags=re.M)
    assert listed == [f"{r.section}.{r.key}" for r in rows]  # every key, once, in the code's order


def test_a_key_without_a_doc_string_is_refused_by_the_reference(monkeypatch):
    """The check the build runs is real: a key declared with no doc is reported by name."""
    import telesurg.scenario as scenario

    fake = scenario.ReferenceRow("simulation", "new_key", "1.0", "s", "", "number", "> 0")
    monkeypatch.setattr(scenario, "reference_rows", lambda: [*reference_rows(), fake])
    _, missing = telesurg_docs.scenario_keys()
    assert missing == ["simulation.new_key"]


def test_every_registered_model_has_its_anchor_in_models_md():
    models_md = (DOCS / "MODELS.md").read_text()
    index, missing = telesurg_docs.model_index(models_md)
    assert missing == []
    registered = telesurg_docs.registered_models()
    assert {kind for kind, *_ in registered} >= {"controller.law (joint space)", "controller.law (task space)",
                                                  "tissue.model", "tissue.motion", "operator.intent",
                                                  "channel.loss", "channel.preset"}
    assert len(index.splitlines()) == len(registered) + 2
    # A model without an anchor is reported: drop one anchor and look.
    _, missing = telesurg_docs.model_index(models_md.replace('<a id="tissue-maxwell"></a>', ""))
    assert missing == ["tissue.model = 'maxwell' (anchor 'tissue-maxwell')"]


def test_the_readme_is_a_front_door():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    commands = re.findall(r"^python3 -m venv .*$", readme, flags=re.M)
    assert commands[:2] == ['python3 -m venv .venv && . .venv/bin/activate && pip install -q . && telesurg run',
                            'python3 -m venv .venv && . .venv/bin/activate && pip install -q ".[test]" && pytest -q']
    assert (ROOT / ".ci" / "run").read_text().rstrip().endswith('pip install -q ".[test]" && pytest -q')
    for link in re.findall(r"\]\((docs/[^)#]+)", readme):
        assert (ROOT / link).exists(), link


@pytest.fixture(scope="module")
def built_site(tmp_path_factory):
    """The site built as the README says, from a tree without the sources an earlier build generated."""
    out = tmp_path_factory.mktemp("site")
    for stale in ("gallery", "reference/api", "reference/generated"):  # generated sources, not the output
        shutil.rmtree(DOCS / stale, ignore_errors=True)
    (DOCS / "sg_execution_times.rst").unlink(missing_ok=True)
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
                          capture_output=True, text=True, timeout=1500, cwd=ROOT)
    assert proc.returncode == 0, f"sphinx-build -W failed:\n{proc.stderr[-6000:]}"
    return out / "html"


@pytest.mark.xdist_group("docs")
def test_the_site_builds_with_no_warning_and_every_page_is_there(built_site):
    html = built_site
    for page in ("index.html", "getting-started.html", "tutorials/index.html", "concepts/closed-loop.html",
                 "guide/sweeps.html", "MODELS.html", "NOTES.html", "benchmarks.html", "changelog.html",
                 "reference/scenario.html", "reference/cli.html", "reference/models.html",
                 "reference/api/telesurg.api.html", "gallery/index.html"):
        assert (html / page).is_file(), page
    scenario_page = (html / "reference" / "scenario.html").read_text()
    for r in reference_rows():
        assert f"{r.section}.{r.key}" in scenario_page
    cli_text = " ".join(re.sub(r"<[^>]+>", "", (html / "reference" / "cli.html").read_text()).split())
    for command in ("run", "check", "scenario", "reproduce", "render", "sweep", "sweep-report", "layout"):
        assert f"telesurg {command} [" in cli_text, command  # each command's usage line
    assert "--set channel.forward_delay=0.5" in cli_text  # options as typed: no smart dashes
    models = (html / "MODELS.html").read_text()
    for _, _, anchor, _ in telesurg_docs.registered_models():
        assert f'id="{anchor}"' in models, anchor


@pytest.mark.xdist_group("docs")
def test_every_gallery_example_ran_and_drew_its_figure(built_site):
    assert len(EXAMPLES) >= 8
    gallery = built_site / "gallery"
    for example in EXAMPLES:
        page = (gallery / f"{example.stem}.html").read_text()
        assert "sphx-glr-single-img" in page or "sphx-glr-multi-img" in page, f"{example.name} drew no figure"
        assert (built_site / "_images" / f"sphx_glr_{example.stem}_thumb.png").is_file()


@pytest.mark.xdist_group("docs")
def test_the_site_has_no_broken_internal_link(built_site):
    linkchecker = shutil.which("linkchecker") or str(Path(sys.executable).with_name("linkchecker"))
    if not Path(linkchecker).exists():
        pytest.skip("linkchecker is not installed (the docs extra has it)")
    # Over HTTP, as a reader gets it (and since linkchecker run as root drops to an account that cannot
    # read pytest's temporary folders).
    handler = functools.partial(_QuietHandler, directory=str(built_site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        proc = subprocess.run([linkchecker, "--no-status", "--no-warnings", "--ignore-url=/_modules/",
                               f"http://127.0.0.1:{server.server_address[1]}/index.html"],
                              capture_output=True, text=True, timeout=900)
    finally:
        server.shutdown()
    assert proc.returncode == 0, proc.stdout[-4000:]
    assert "0 errors found" in proc.stdout or "no errors found" in proc.stdout.lower(), proc.stdout[-2000:]


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass
