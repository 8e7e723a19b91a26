"""The toolkit's version: pyproject.toml's ``version``, read from the installed distribution's
metadata (``importlib.metadata``); FALLBACK where the distribution is not installed (the source
tree used without ``pip install``). ``dynamics.__version__``, ``planner.__version__`` and
``limit-check --version`` all come from here."""

from __future__ import annotations

__all__ = ["DISTRIBUTION", "FALLBACK", "version"]

DISTRIBUTION = "elastic-motion"
FALLBACK = "0.1.0"  # equal to pyproject.toml's version (tests/test_usability.py checks it)


def version() -> str:
    """The installed distribution's version, else FALLBACK."""
    from importlib import metadata

    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return FALLBACK
