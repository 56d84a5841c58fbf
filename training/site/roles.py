"""A Python-Markdown extension: the docstrings' reST roles (``:func:`~a.f```) as code spans.

mkdocstrings renders numpydoc docstrings as Markdown, where a reST role would show as
``:func:`` followed by code; this preprocessor turns each role into a code span of its
target (:func:`training.site.docstrings.roles_to_code`). Used by ``mkdocs.yml`` as
``training.site.roles``.
"""

from __future__ import annotations

from markdown import Extension, Markdown
from markdown.preprocessors import Preprocessor

from training.site.docstrings import roles_to_code

__all__ = ["RolesExtension", "makeExtension"]


class _Roles(Preprocessor):
    def run(self, lines: list[str]) -> list[str]:
        return roles_to_code("\n".join(lines)).split("\n")


class RolesExtension(Extension):
    """Register the preprocessor (before the block parser)."""

    def extendMarkdown(self, md: Markdown) -> None:  # noqa: N802 (Python-Markdown's name)
        md.preprocessors.register(_Roles(md), "rest_roles", 27)


def makeExtension(**kwargs) -> RolesExtension:  # noqa: N802 (the loader's name)
    """The extension, as Python-Markdown's loader expects."""
    return RolesExtension(**kwargs)
