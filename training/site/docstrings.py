"""From the code's docstrings (numpydoc with reST roles) to Markdown for the site.

The environments' docstrings carry their task in bold-headed paragraphs
(``**Observation** ...``, ``**Action** ...``, ``**Reward** ...``); the configs carry their
fields in a numpydoc ``Parameters`` section. :func:`sections` and :func:`parameters` read
them, and :func:`to_markdown` turns reST roles, double back-quotes and simple tables into
Markdown, so that a card says exactly what the docstring says.
"""

from __future__ import annotations

import inspect
import re

__all__ = ["ROLE", "parameters", "roles_to_code", "sections", "summary", "to_markdown"]

ROLE = re.compile(r":(?:class|mod|func|meth|attr|data|obj|exc):`~?([^`]+)`")
"""A reST cross-reference role (``:class:`~a.b.C```); group 1 is the target."""


def roles_to_code(text: str) -> str:
    """reST roles as Markdown code spans of the target's last name (``:func:`~a.f``` is
    ```f```; a role with a title, ``:meth:`title <a.f>```, keeps the title)."""

    def code(m: re.Match) -> str:
        target = m.group(1)
        if "<" in target:
            return "`" + target.split("<")[0].strip() + "`"
        return "`" + target.rsplit(".", 1)[-1] + "`"

    return ROLE.sub(code, text)


_BORDER = re.compile(r"\s*=+(\s+=+)+\s*")
_BOLD_HEAD = re.compile(r"^\*\*([A-Za-z][A-Za-z ]*?)\.?\*\*[.:]?\s*")


def _table(lines: list[str]) -> list[str]:
    """A reST simple table (``=====  ====`` borders) as a Markdown table."""
    border = lines[0]
    spans = [(m.start(), m.end()) for m in re.finditer(r"=+", border)]
    rows = []
    for line in lines[1:]:
        if _BORDER.fullmatch(line):
            continue
        cells = []
        for i, (start, _) in enumerate(spans):
            stop = spans[i + 1][0] if i + 1 < len(spans) else len(line)
            cells.append(line[start:stop].strip().replace("|", "\\|"))
        rows.append(cells)
    if not rows:
        return []
    out = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(spans)]
    out += ["| " + " | ".join(cells) + " |" for cells in rows[1:]]
    return out


def to_markdown(text: str) -> str:
    """reST roles and literals as Markdown code, simple tables as Markdown tables."""
    text = roles_to_code(text)
    text = re.sub(r"``(.+?)``", r"`\1`", text, flags=re.S)
    lines, out, i = text.splitlines(), [], 0
    while i < len(lines):
        if _BORDER.fullmatch(lines[i]):
            j, borders = i, 0
            while j < len(lines) and borders < 3:
                if _BORDER.fullmatch(lines[j]):
                    borders += 1
                j += 1
            indent = len(lines[i]) - len(lines[i].lstrip())
            out += ["", *_table([s[indent:] for s in lines[i:j]]), ""]
            i = j
            continue
        out.append(lines[i])
        i += 1
    return "\n".join(out).strip()


def _paragraphs(doc: str) -> list[str]:
    return [p.strip() for p in re.split(r"\n\s*\n", doc) if p.strip()]


def summary(obj: object) -> str:
    """The docstring's first paragraph, as Markdown."""
    doc = inspect.getdoc(obj) or ""
    return to_markdown(_paragraphs(doc)[0]) if doc else ""


def sections(obj: object) -> dict[str, str]:
    """The bold-headed paragraphs of a docstring (``**Action** ...``), by heading, as
    Markdown without the heading; a paragraph runs until the next heading or the
    numpydoc ``Parameters`` section."""
    doc = inspect.getdoc(obj) or ""
    doc = doc.split("\nParameters\n---")[0]
    out: dict[str, str] = {}
    current: str | None = None
    for para in _paragraphs(doc)[1:]:
        m = _BOLD_HEAD.match(para)
        if m:
            current = m.group(1).strip()
            out[current] = para[m.end() :]
        elif current is not None:
            out[current] += "\n\n" + para
    return {key: to_markdown(value) for key, value in out.items()}


def parameters(obj: object) -> dict[str, tuple[str, str]]:
    """The numpydoc ``Parameters`` section: ``{name: (type, description)}``; a line that
    names several fields (``a, b : float``) gives each the same entry."""
    doc = inspect.getdoc(obj) or ""
    m = re.search(r"\nParameters\n-+\n(.*?)(?:\n\S[^\n]*\n-+\n|\Z)", doc, re.S)
    if not m:
        return {}
    out: dict[str, tuple[str, str]] = {}
    names: list[str] = []
    kind, desc = "", []

    def flush() -> None:
        text = to_markdown(" ".join(desc)).replace("\n", " ")
        for name in names:
            out[name] = (kind, text)

    for line in m.group(1).splitlines():
        if line and not line[0].isspace():
            flush()
            head, _, kind = line.partition(" : ")
            names = [n.strip() for n in head.split(",") if n.strip()]
            kind, desc = kind.strip(), []
        elif line.strip():
            desc.append(line.strip())
    flush()
    return out
