"""Open the built site in headless Chromium as a reader would (Playwright, Debian's
Chromium): every env card renders, its animation loads, no console error appears.

``python -m training.site.browse SITE_DIR [--screenshots DIR]`` serves ``SITE_DIR`` (the
output of ``mkdocs build``) on a local port, opens the pages of :data:`PAGES` and the
env cards, prints what is wrong (exit 1 if anything is) and with ``--screenshots``
writes the screenshots of :data:`SCREENSHOTS` (the two committed under
``docs/screenshots/``).
"""

from __future__ import annotations

import argparse
import functools
import http.server
import shutil
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from seff_gym.envs.registration import ALL_IDS
from training.site.cards import slug

__all__ = ["PAGES", "SCREENSHOTS", "check_site", "chromium_path", "main"]

PAGES: tuple[str, ...] = ("", "envs/", "api/dynamics/", "figures/") + tuple(
    f"envs/{slug(i)}/" for i in ALL_IDS
)
"""The pages opened (site-relative URLs): home, the env index and cards, an API page."""

SCREENSHOTS: dict[str, str] = {
    "envs/SeffTracking-v0/": "env-card-SeffTracking-v0.png",
    "api/dynamics/": "api-dynamics.png",
}
"""Page -> screenshot file name."""


def chromium_path() -> str | None:
    """Debian's Chromium (``apt-get install chromium``), or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 (the base class's name)
        pass


@contextmanager
def _served(site: Path) -> Iterator[str]:
    handler = functools.partial(_Quiet, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()


_CHECK = """() => {
  const imgs = Array.from(document.querySelectorAll('article img'));
  return {
    h1: (document.querySelector('article h1') || {}).textContent || '',
    tables: document.querySelectorAll('article table').length,
    maths: document.querySelectorAll('article math').length,
    images: imgs.map(i => ({src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0,
                            w: i.naturalWidth})),
  };
}"""


def _watched_page(browser: Any, problems: list[str]) -> Any:
    """A new page whose console errors, page errors, failed requests and HTTP errors are
    appended to ``problems``."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.on(
        "console",
        lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None,
    )
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
    page.on(
        "response",
        lambda r: problems.append(f"HTTP {r.status}: {r.url}") if r.status >= 400 else None,
    )
    return page


def check_site(
    site: Path, pages: tuple[str, ...] = PAGES, screenshots: Path | None = None
) -> dict[str, dict]:
    """``{page: report}``: each report holds the page's ``problems`` (console errors,
    page errors, failed requests, HTTP errors, images that did not load, a card without
    its title, tables or animation) and what was found (``h1``, ``tables``, ``maths``,
    ``images``)."""
    from playwright.sync_api import sync_playwright

    exe = chromium_path()
    if exe is None:
        raise RuntimeError("no Chromium found (Debian: apt-get install chromium)")
    reports: dict[str, dict] = {}
    with _served(site) as base, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        try:
            for rel in pages:
                # a page of its own per address: requests that a page still has in flight
                # when it is left (the search worker, fetched late) are aborted by leaving
                # it, and must not count against the next page
                problems: list[str] = []
                page = _watched_page(browser, problems)
                page.goto(base + rel, wait_until="networkidle")
                found = page.evaluate(_CHECK)
                issues = list(problems)
                for img in found["images"]:
                    if not img["ok"]:
                        issues.append(f"image did not load: {img['src']}")
                if rel.startswith("envs/") and rel != "envs/":
                    if not found["h1"].strip().startswith(rel.split("/")[1]):
                        issues.append(f"title {found['h1']!r}")
                    if found["tables"] < 4:
                        issues.append(f"{found['tables']} tables")
                    if not any(i["src"].endswith(".gif") and i["ok"] for i in found["images"]):
                        issues.append("no animation loaded")
                reports[rel] = {**found, "problems": issues}
                if screenshots is not None and rel in SCREENSHOTS:
                    screenshots.mkdir(parents=True, exist_ok=True)
                    page.screenshot(path=str(screenshots / SCREENSHOTS[rel]))
                page.close()  # what its closing aborts lands in this page's own list
        finally:
            browser.close()
    return reports


def main(argv: list[str] | None = None) -> int:
    """Check a built site (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m training.site.browse")
    parser.add_argument("site", help="the built site (mkdocs build's site_dir)")
    parser.add_argument("--screenshots", default=None, help="write the screenshots here")
    args = parser.parse_args(argv)
    shots = None if args.screenshots is None else Path(args.screenshots)
    reports = check_site(Path(args.site), screenshots=shots)
    bad = 0
    for rel, report in reports.items():
        status = "ok" if not report["problems"] else "; ".join(report["problems"])
        bad += bool(report["problems"])
        print(f"/{rel}: {status}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
