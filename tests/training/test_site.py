"""The documentation site: env cards generated from the code, the Markdown helpers, the
navigation, the animations, and the built site opened in headless Chromium."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from seff_gym.envs.registration import ALL_IDS, ENTRY_POINTS, VERSION_HISTORY
from training.site.cards import baseline_tables, card, entry_class, slug
from training.site.docstrings import parameters, sections, to_markdown

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_card_says_what_the_code_does(env_id):
    text = card(env_id, ROOT / "results", ROOT / "docs" / "media")
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    assert text.startswith(f"# {slug(env_id)}\n")
    for key, value in info.items():
        assert f"| `{key}` | {np.asarray(value).dtype} | {np.asarray(value).shape} |" in text
    config_class = entry_class(ENTRY_POINTS[env_id][0]).config_class
    for f in dataclasses.fields(config_class):
        assert f"| `{f.name}` |" in text, f.name
        if "valid" in f.metadata:
            assert str(f.metadata["valid"]).replace("|", "\\|") in text, f.name
    labels = env.unwrapped.model.observation_labels()
    assert f"| 0 | `{labels[0]}` | {env.observation_space.low[0]:.6g} |" in text
    for mode in ("NEXT_STEP", "SAME_STEP", "DISABLED"):
        assert f"`{mode}`" in text
    for line in VERSION_HISTORY[env_id]:
        assert line in text
    for head in ("## Action space", "## Reward", "## Episode", "## Info", "## Baselines"):
        assert head in text
    assert f"../media/{slug(env_id)}.gif" in text  # the committed animation
    assert "No committed baseline table" not in text


def test_baseline_tables_are_the_committed_sections(tmp_path):
    (tmp_path / "results.md").write_text(
        "### SeffTracking-v0\n\n| a |\n|---|\n| 1 |\n\n### SeffSunTracking-v0\n\n| b |\n"
    )
    lines = baseline_tables("seff_gym/SeffTracking-v0", tmp_path)
    assert "| 1 |" in lines and "| b |" not in lines


def test_docstring_helpers():
    text = to_markdown(
        "See :class:`~a.b.Thing` and ``x``.\n\n=====  =====\nindex  feature\n=====  =====\n"
        "0      |w|\n=====  =====\n"
    )
    assert "`Thing`" in text and "`x`" in text
    assert "| index | feature |" in text and "| 0 | \\|w\\| |" in text

    class Demo:
        """Summary.

        **Action** ``Box``: torque.

        More about it.

        **Reward** in [0, 1].

        Parameters
        ----------
        a, b : float
            Two numbers.
        c : int
            One more.
        """

    assert sections(Demo) == {"Action": "`Box`: torque.\n\nMore about it.", "Reward": "in [0, 1]."}
    assert parameters(Demo) == {
        "a": ("float", "Two numbers."),
        "b": ("float", "Two numbers."),
        "c": ("int", "One more."),
    }


def test_mathml_extension_renders_equations_and_leaves_code_alone():
    markdown = pytest.importorskip("markdown")
    pytest.importorskip("latex2mathml")
    html = markdown.markdown(
        r"Euler: $I\dot\omega = \tau$, `$HOME` costs $ 5; $$x^2$$",
        extensions=["training.site.mathml"],
    )
    assert html.count("<math") == 2 and 'display="block"' in html
    assert "<code>$HOME</code>" in html and "costs $ 5" in html


def test_roles_extension_turns_rest_roles_into_code():
    markdown = pytest.importorskip("markdown")
    html = markdown.markdown(
        "see :func:`~a.b.f` and :meth:`the step <a.Env.step>`", extensions=["training.site.roles"]
    )
    assert html == "<p>see <code>f</code> and <code>the step</code></p>"


def test_navigation_lists_every_card_and_page():
    config = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=yaml.BaseLoader)

    def pages(node):
        if isinstance(node, str):
            yield node
        elif isinstance(node, list):
            for item in node:
                yield from pages(item)
        elif isinstance(node, dict):
            for value in node.values():
                yield from pages(value)

    nav = set(pages(config["nav"]))
    for env_id in ALL_IDS:
        assert f"envs/{slug(env_id)}.md" in nav, env_id
    for page in (ROOT / "docs").glob("*.md"):
        assert page.name in nav, page.name


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_every_id_has_its_animation(env_id):
    from PIL import Image

    note = json.loads((ROOT / "docs" / "media" / f"{slug(env_id)}.json").read_text())
    assert note["id"] == env_id and note["steps"] > 0 and note["command"].endswith(slug(env_id))
    gif = ROOT / "docs" / "media" / f"{slug(env_id)}.gif"
    assert gif.stat().st_size < 1_000_000
    with Image.open(gif) as image:
        assert image.n_frames == note["frames"] > 10


def test_site_builds_strictly_and_reads_in_chromium(tmp_path):
    """``mkdocs build --strict``, then every page of ``browse.PAGES`` in headless Chromium:
    no console error, no failed request, every image (the animations) loaded, MathML on
    the API page."""
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocs_gen_files")
    pytest.importorskip("playwright")
    from training.site.browse import check_site, chromium_path

    if chromium_path() is None:
        pytest.skip("no Chromium (Debian: apt-get install chromium; .ci/run installs it)")
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(site)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    reports = check_site(site)
    problems = {page: r["problems"] for page, r in reports.items() if r["problems"]}
    assert not problems, problems
    assert reports["api/dynamics/"]["maths"] > 0
