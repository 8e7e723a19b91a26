"""toppra, imported without what it imports for its own plots: ``toppra.algorithm`` imports
``matplotlib.pyplot`` (about 0.85 s, more than the rest of toppra) at module level for plotting
methods we never call, so ``matplotlib.pyplot`` is deferred (:func:`dynamics._lazy.defer_import`:
loaded on its first use, by anyone) before toppra is imported. The modules of this package
that use toppra import it from here."""

from __future__ import annotations

from dynamics._lazy import defer_import

defer_import("matplotlib.pyplot")

import toppra  # noqa: E402  (after the deferral)
import toppra.algorithm  # noqa: E402
import toppra.constraint  # noqa: E402
from toppra.interpolator import AbstractGeometricPath  # noqa: E402

__all__ = ["AbstractGeometricPath", "toppra"]
