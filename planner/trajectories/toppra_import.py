"""toppra, imported without what it imports for code we never run: ``toppra.algorithm`` imports
``matplotlib.pyplot`` (about 0.85 s, more than the rest of toppra) at module level for plotting
methods we never call, and ``toppra.interpolator`` and ``toppra.simplepath`` import
``scipy.interpolate`` (about 0.3 s, with ``scipy.optimize`` and ``scipy.special``) for their
spline paths, where we pass our own path (``toppra_path.py``); its ECOS solver wrapper imports
``scipy.sparse``. So ``matplotlib.pyplot`` and ``scipy.sparse`` are deferred
(:func:`dynamics._lazy.defer_import`: loaded on first use, by anyone) and toppra's
``scipy.interpolate`` names are stand-ins that import it on first use
(:func:`dynamics._lazy.deferred_names`; our own modules import ``scipy.interpolate`` itself).
The modules of this package that use toppra import it from here."""

from __future__ import annotations

from dynamics._lazy import defer_import, deferred_names

defer_import("matplotlib.pyplot")
defer_import("scipy.sparse")

#: what toppra imports from scipy.interpolate (interpolator.py, simplepath.py; toppra 0.6)
TOPPRA_SPLINES = ("BPoly", "CubicSpline", "PPoly", "UnivariateSpline")

with deferred_names("scipy.interpolate", TOPPRA_SPLINES):
    import toppra  # noqa: E402  (after the deferrals)
    import toppra.algorithm  # noqa: E402
    import toppra.constraint  # noqa: E402
    from toppra.interpolator import AbstractGeometricPath  # noqa: E402

__all__ = ["AbstractGeometricPath", "toppra"]
