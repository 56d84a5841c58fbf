"""The generated pages of the documentation site (run by ``mkdocs build`` through the
``gen-files`` plugin: ``docs/gen_pages.py`` calls :func:`generate`).

* ``index.md``: the README, its links rewritten for the site;
* ``envs/index.md`` and one card per registered id (:mod:`training.site.cards`);
* ``api/*.md``: the API reference (mkdocstrings) of the public surface, by layer;
* ``changelog.md``: ``CHANGELOG.md``;
* the committed result figures (``results/**/*.png``) under ``results/``, and the
  ``docs/`` pages' links to ``../results/`` pointed at them.

Nothing here is written into the repository: the plugin keeps the files in the build.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from seff_gym.envs.registration import ALL_IDS, ENTRY_POINTS
from training.site.cards import card, entry_class, slug
from training.site.docstrings import summary

__all__ = ["API", "generate", "rewrite_links"]

API: dict[str, tuple[str, ...]] = {
    "engine": (
        "seff_gym.engine.geometry",
        "seff_gym.engine.area",
        "seff_gym.engine.area_range",
        "seff_gym.engine.sun",
        "seff_gym.engine.mesh",
        "seff_gym.engine.power",
    ),
    "dynamics": (
        "seff_gym.dynamics.attitude",
        "seff_gym.dynamics.flight",
        "seff_gym.dynamics.wheels",
        "seff_gym.dynamics.orbit",
        "seff_gym.dynamics.atmosphere",
        "seff_gym.dynamics.disturbances",
        "seff_gym.dynamics.sensors",
        "seff_gym.dynamics.randomization",
        "seff_gym.dynamics.relative_orbit",
        "seff_gym.dynamics.mean_elements",
        "seff_gym.dynamics.earth",
    ),
    "envs": (
        "seff_gym.envs.registration",
        "seff_gym.envs.shell",
        "seff_gym.envs.attitude.config",
        "seff_gym.envs.attitude.env",
        "seff_gym.envs.attitude.references",
        "seff_gym.envs.formation.config",
        "seff_gym.envs.formation.env",
        "seff_gym.envs.constellation.config",
        "seff_gym.envs.constellation.env",
        "seff_gym.multiagent.constellation_v0",
    ),
    "baselines": (
        "baselines.backstepping",
        "baselines.smooth_backstepping",
        "baselines.mppi",
        "baselines.laws",
        "baselines.formation.laws",
        "baselines.constellation",
    ),
    "training": (
        "training.cli",
        "training.train",
        "training.algorithms",
        "training.evaluate",
        "training.tune",
        "training.protocol",
        "training.statistics",
        "training.artifacts",
    ),
}
"""The API reference's pages (one per layer) and the modules on each."""

_TITLES = {
    "engine": "Engine: S_eff, geometry, meshes",
    "dynamics": "Dynamics: attitude, flight plant, orbits",
    "envs": "Environments",
    "baselines": "Baselines",
    "training": "Training and evaluation",
}


def rewrite_links(markdown: str, page: str) -> str:
    """Links of a repository page as the site serves it: from the README (``page`` =
    ``'README.md'``) ``docs/x.md`` is ``x.md`` and ``CHANGELOG.md`` is ``changelog.md``;
    from a ``docs/`` page ``../results/`` is ``results/`` (the figures are copied there)."""
    if page == "README.md":
        markdown = re.sub(r"\]\(docs/", "](", markdown)
        return markdown.replace("](CHANGELOG.md)", "](changelog.md)")
    depth = page.count("/")
    above, here = "../" * (depth + 1), "../" * depth
    return markdown.replace(f"]({above}results/", f"]({here}results/")


def _envs_index() -> str:
    rows = ["# Environments", "", "| id | task |", "|---|---|"]
    for env_id in ALL_IDS:
        text = summary(entry_class(ENTRY_POINTS[env_id][0]))
        rows.append(f"| [`{env_id}`]({slug(env_id)}.md) | {text} |")
    return "\n".join(rows) + "\n"


def generate(open_file: Callable[..., IO[Any]], root: Path) -> list[str]:
    """Write every generated page with ``open_file(path, mode)`` (the plugin's
    ``mkdocs_gen_files.open``) from the repository at ``root``; returns the paths."""
    written: list[str] = []

    def put(path: str, text: str | bytes) -> None:
        mode = "wb" if isinstance(text, bytes) else "w"
        with open_file(path, mode) as fh:
            fh.write(text)
        written.append(path)

    put("index.md", rewrite_links((root / "README.md").read_text(), "README.md"))
    put("changelog.md", (root / "CHANGELOG.md").read_text())
    for page in sorted((root / "docs").rglob("*.md")):
        rel = page.relative_to(root / "docs").as_posix()
        text = page.read_text()
        new = rewrite_links(text, rel)
        if new != text:
            put(rel, new)
    for figure in sorted((root / "results").rglob("*.png")):
        put(figure.relative_to(root).as_posix(), figure.read_bytes())
    put("envs/index.md", _envs_index())
    for env_id in ALL_IDS:
        put(f"envs/{slug(env_id)}.md", card(env_id, root / "results", root / "docs" / "media"))
    for name, modules in API.items():
        body = [f"# {_TITLES[name]}", ""]
        for module in modules:
            body += [f"## `{module}`", "", f"::: {module}"]
            body += ["    options:", "      heading_level: 3", ""]
        put(f"api/{name}.md", "\n".join(body))
    return written
