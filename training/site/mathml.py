"""A Python-Markdown extension: ``$...$`` and ``$$...$$`` LaTeX as MathML, at build time.

The site renders the docstrings' and pages' equations without JavaScript or a network:
``latex2mathml`` converts them while the page is built, and browsers draw MathML natively.
Code spans and blocks are left alone (the pattern runs after them); a dollar sign followed
or preceded by a space is not a delimiter, so prices and shell variables stay text.
Used by ``mkdocs.yml`` as ``training.site.mathml``.
"""

from __future__ import annotations

from latex2mathml.converter import convert
from markdown import Extension, Markdown
from markdown.inlinepatterns import InlineProcessor

__all__ = ["MathMLExtension", "makeExtension", "to_mathml"]

_DISPLAY = r"\$\$(.+?)\$\$"
_INLINE = r"(?<![\\$\w])\$(?=\S)([^$\n]+?)(?<=\S)\$(?![\w$])"


def to_mathml(latex: str, display: bool = False) -> str:
    """``latex`` as a MathML ``<math>`` element (``display="block"`` for display math)."""
    return convert(latex.strip(), display="block" if display else "inline")


class _Math(InlineProcessor):
    def __init__(self, pattern: str, md: Markdown, display: bool) -> None:
        super().__init__(pattern, md)
        self.display = display

    def handleMatch(self, m, data):  # noqa: N802 (Python-Markdown's name)
        html = to_mathml(m.group(1), self.display)
        return self.md.htmlStash.store(html), m.start(0), m.end(0)


class MathMLExtension(Extension):
    """Register the display and inline math patterns (after code spans, priority 185)."""

    def extendMarkdown(self, md: Markdown) -> None:  # noqa: N802
        md.inlinePatterns.register(_Math(_DISPLAY, md, True), "mathml_display", 186)
        md.inlinePatterns.register(_Math(_INLINE, md, False), "mathml_inline", 185)


def makeExtension(**kwargs) -> MathMLExtension:  # noqa: N802 (the loader's name)
    """The extension, as Python-Markdown's loader expects."""
    return MathMLExtension(**kwargs)
