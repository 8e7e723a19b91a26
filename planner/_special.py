"""The special functions of scipy the planner uses, without importing the ``scipy.special``
package (0.5-0.8 s of a command: it wraps each of its functions for the array API and rewrites
their docstrings). With ``SCIPY_ARRAY_API`` unset (scipy's default) its public functions are
the ufuncs of ``scipy.special._ufuncs`` themselves (``tests/test_startup.py`` checks that they
are the same objects), imported from there; ``scipy.special`` itself stays deferred
(:func:`dynamics._lazy.defer_import`) and runs in place at its first use by anyone.

* :func:`gammainc`, :func:`gammainccinv`, :func:`gammaln`: the filtered step's closed forms
  (``trajectories/filtered_step.py``);
* :func:`gammaincinv`: the chi-square quantile of the log fits (``samples/lsq_spline.py``);
* :func:`betainc`, :func:`eval_jacobi`: the waypoint path's smoothstep
  (``trajectories/waypoint_path.py``).
"""

from __future__ import annotations

import scipy

from dynamics._lazy import defer_import

defer_import("scipy.special")

from scipy.special._ufuncs import (  # noqa: E402  (after the deferral)
    betainc, eval_jacobi, gammainc, gammainccinv, gammaincinv, gammaln)

__all__ = ["betainc", "eval_jacobi", "gammainc", "gammainccinv", "gammaincinv", "gammaln"]

del scipy
