"""A griffe extension for the API reference: the docstrings' Sphinx roles as Markdown code.

The docstrings are prose with a few reStructuredText roles (``:class:`Candidate```,
``:func:`check_limits```); Markdown would show the role's name. Each role becomes the code
span of its target (``Candidate``, a leading ``~`` or ``.`` dropped); the text is otherwise
left as written. mkdocs.yml loads this file (``extensions: [docs/griffe_roles.py]``).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:class|func|meth|attr|mod|data|exc|obj):`~?\.?([^`]+)`")


def markdown(text: str) -> str:
    """``text`` with every Sphinx role written as the code span of its target."""
    return ROLE.sub(lambda match: f"`{match.group(1)}`", text)


class SphinxRoles(griffe.Extension):
    """Rewrites the roles of every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
