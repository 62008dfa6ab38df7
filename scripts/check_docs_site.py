"""Check the built documentation site as a reader sees it, in a real browser, and screenshot it.

    python scripts/check_docs_site.py [--html docs/_build/html] [--screens docs/_static/screens]

Serves the built site on 127.0.0.1, opens every page in headless Chromium (playwright-core, the
``foxglove-view`` tool's Chromium and node modules) and fails on console errors, page errors, failed
requests, broken images and videos that cannot play; screenshots the index, a tutorial, the gallery, an
API page and the video tutorial into ``--screens``; then runs ``linkchecker`` over the site for broken
internal links. Exit 0 when all is well, 1 listing each problem, 2 when the site or a tool is missing.

Build the site first: ``pip install ".[docs]" && sphinx-build -W docs docs/_build/html``.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCREENS = {  # page -> screenshot name
    "index.html": "index.png",
    "tutorials/reproduce-paper.html": "tutorial-reproduce-paper.png",
    "gallery/index.html": "gallery.png",
    "reference/api/telesurg.api.html": "api-telesurg-api.png",
    "tutorials/video.html": "tutorial-video.png",
}


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:  # the browser's requests are checked, not printed
        pass


class _Server(http.server.ThreadingHTTPServer):
    def handle_error(self, request, client_address) -> None:
        """A browser that stops reading (a video it has enough of) is not an error of the site."""
        if not isinstance(sys.exc_info()[1], (BrokenPipeError, ConnectionResetError)):
            super().handle_error(request, client_address)


def serve(folder: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    """An HTTP server for ``folder`` on a free loopback port, running on a daemon thread."""
    handler = functools.partial(_QuietHandler, directory=str(folder))
    server = _Server(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def pages_of(html: Path) -> list[str]:
    """Every page of the site, as paths from its root (viewcode's source listings left out)."""
    return sorted(str(p.relative_to(html)) for p in html.rglob("*.html")
                  if not str(p.relative_to(html)).startswith(("_modules/", "_sources/", "_static/")))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--html", type=Path, default=ROOT / "docs" / "_build" / "html")
    parser.add_argument("--screens", type=Path, default=ROOT / "docs" / "_static" / "screens")
    parser.add_argument("--chromium", default=os.environ.get("CHROMIUM", "/usr/lib/chromium/chromium"))
    parser.add_argument("--node-modules", type=Path,
                        default=Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "foxglove-view"
                        / "node_modules")
    args = parser.parse_args(argv)
    if not (args.html / "index.html").is_file():
        print(f"check_docs_site: no site at {args.html} (build it: sphinx-build -W docs docs/_build/html)",
              file=sys.stderr)
        return 2
    if not Path(args.chromium).is_file() or not (args.node_modules / "playwright-core").is_dir():
        print(f"check_docs_site: needs Chromium ({args.chromium}) and playwright-core in {args.node_modules}: "
              "run ../shared/tools/foxglove-view once to install both", file=sys.stderr)
        return 2
    linkchecker = shutil.which("linkchecker")
    if linkchecker is None:
        print("check_docs_site: needs linkchecker (pip install \".[docs]\")", file=sys.stderr)
        return 2
    args.screens.mkdir(parents=True, exist_ok=True)
    server, base = serve(args.html)
    pages = pages_of(args.html)
    problems: list[str] = []
    try:
        config = {"base": base, "pages": pages, "chromium": args.chromium, "width": 1400, "height": 1000,
                  "screens": [[page, str(args.screens / name)] for page, name in SCREENS.items()]}
        missing = [page for page in SCREENS if page not in pages]
        problems += [f"{page}: page to screenshot is not in the site" for page in missing]
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(config, f)
        env = {**os.environ, "NODE_PATH": str(args.node_modules)}
        proc = subprocess.run(["node", str(ROOT / "scripts" / "check_docs_site.js"), f.name],
                              capture_output=True, text=True, env=env, timeout=1800)
        os.unlink(f.name)
        if proc.returncode != 0:
            print(f"check_docs_site: the browser failed: {proc.stderr.strip()[-2000:]}", file=sys.stderr)
            return 1
        results = json.loads(proc.stdout)
        images = sum(r["images"] for r in results)
        videos = sum(r["videos"] for r in results)
        for r in results:
            problems += [f"{r['path']}: {p}" for p in r["problems"]]
        print(f"browser: {len(results)} pages, {images} images, {videos} videos checked; "
              f"screenshots in {args.screens}")
        links = subprocess.run([linkchecker, "--no-status", "--no-warnings", "--ignore-url=^mailto:",
                                "--ignore-url=/_modules/", base + "index.html"],
                               capture_output=True, text=True, timeout=1800)
        if links.returncode != 0:
            problems.append("linkchecker found broken internal links:\n" + links.stdout.strip()[-4000:])
        else:
            print("linkchecker: no broken internal link")
    finally:
        server.shutdown()
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
