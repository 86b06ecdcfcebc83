"""The solver layer: :func:`simulate` and its methods.

``exact``
    piecewise-exact for piecewise-polynomial inputs (:mod:`resvib.solvers.exact`: the
    modal closed form, or the augmented matrix exponential for defective models);
``rk4``, ``newmark``, ``cvodes``
    fixed-step and adaptive integrators (:mod:`resvib.solvers.stepping`).

The modal closed form batched over many cases (sweeps, window energies) is
:mod:`resvib.solvers.modal`; Newmark's method for matrices that change along the run
(M(t), C(t), K(t) given by callables, as a machine carried along a path has them) is
:mod:`resvib.solvers.varying`, and :mod:`resvib.solvers.reduced` is the room reserved for
its reduced form. The layer imports the model, the signals and the response, never the
systems, control or design rooms above it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import ResvibError
from ..model import LinearModel
from ..names import SOLVER_METHODS
from ..response import Response
from ..signals import time_grid
from .exact import exact
from .resolution import check_resolution
from .stepping import INTEGRATORS

__all__ = ["METHODS", "check_resolution", "exact", "simulate"]

#: The methods of :func:`simulate`: ``exact`` and the integrators (their names are kept
#: with the other option names in :mod:`resvib.names`; ``tests/test_startup.py`` checks
#: that they are the integrators').
METHODS = SOLVER_METHODS


def simulate(
    model: LinearModel,
    inputs: Mapping[str, object] | None,
    t_end: float,
    dt: float,
    method: str = "exact",
    initial_state: np.ndarray | None = None,
    **options,
) -> Response:
    """Response of ``model`` to ``inputs`` on the grid 0, dt, ..., t_end.

    Parameters
    ----------
    model : LinearModel
    inputs : mapping of input name to signal
        Motion profiles, PiecewisePolynomials or constants; missing inputs are 0.
    t_end, dt : float
        End time and output step, s.
    method : {'exact', 'rk4', 'newmark', 'cvodes'}
    initial_state : array_like, shape (2n,), optional
        [q, q'] at t = 0, SI (m or rad, and per s); default rest at q = 0.
    **options
        Method options, e.g. ``gamma`` for Newmark (amplitude decay factor) or
        ``rtol``/``atol`` for CVODES. Unknown options are rejected.

    Returns
    -------
    Response
    """
    # held per sample: t, q, q', q'' and the inputs (the integrators' own work arrays are
    # of the same order)
    per_sample = 8.0 * (1 + 3 * model.n_dof + 3 * model.n_inputs + len(model.output_names))
    times = time_grid(t_end, dt, bytes_per_sample=per_sample)
    if method == "exact":
        if options:
            raise ResvibError(f"method 'exact' takes no options, got {sorted(options)}")
        return exact(model, inputs, times, initial_state)
    if method not in METHODS:
        raise ResvibError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    return INTEGRATORS[method](model, inputs, times, initial_state, **options)
