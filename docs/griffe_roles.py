"""A griffe extension for the API reference: the docstrings' Sphinx roles as Markdown code.

The docstrings are prose with a few reStructuredText roles (``:class:`Candidate```,
``:func:`check_limits```); Markdown would show the role's name. Each role becomes the code
span of its target (``Candidate``, a leading ``~`` or ``.`` dropped). A unit in brackets after
a bracketed text (``the times [t_lo, t_hi] [s]``) would be read as a reference link to ``s``:
its bracket is escaped (outside code spans). The text is otherwise left as written.
mkdocs.yml loads this file (``extensions: [docs/griffe_roles.py]``).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:class|func|meth|attr|mod|data|exc|obj):`~?\.?([^`]+)`")
CODE = re.compile(r"(`+)[^`]*?\1")    # a code span: a run of backticks, up to the same run
UNIT = re.compile(r"\](\s*)\[")       # "] [" : a second bracket that Markdown reads as a link


def markdown(text: str) -> str:
    """``text`` with every Sphinx role written as the code span of its target, and a bracket
    after a bracket (a unit: ``[lo, hi] [s]``) escaped outside code spans."""
    text = ROLE.sub(lambda match: f"`{match.group(1)}`", text)
    parts, last = [], 0
    for span in CODE.finditer(text):
        parts += [UNIT.sub(r"]\1\\[", text[last:span.start()]), span.group(0)]
        last = span.end()
    return "".join(parts + [UNIT.sub(r"]\1\\[", text[last:])])


class SphinxRoles(griffe.Extension):
    """Rewrites the roles of every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
