"""Unknown keywords are errors, never silently dropped.

A misspelt option (``gama=0.1`` for ``gamma``) that is quietly ignored gives a result
that looks right and is not. Every public function or method that takes ``**kwargs``
(the public objects of :mod:`tests.test_docstrings`) therefore has an entry in
:data:`CALLS`: a minimal valid call, which must succeed, and the same call with one
unknown keyword, which must raise :class:`resvib.ResvibError` (or the ``TypeError`` that
Python raises for an unexpected keyword) whose message names that keyword.
:func:`test_every_var_keyword_callable_is_in_the_table` fails when a new ``**`` callable
is added without an entry.
"""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from resvib import ResvibError
from resvib.control import continuous, placement
from resvib.design import move
from resvib.io import load_system
from resvib.solvers import simulate, stepping
from resvib.systems.laminate import Laminate, Ply
from resvib.systems.link import Link

from .test_docstrings import _signature, public_objects

#: The keyword no callable knows.
BOGUS = "bogus_option"


def _chain_model():
    return load_system("thesis-chain").linear_model()


def _short_beam():
    return dataclasses.replace(load_system("thesis-cantilever"), elements=3)


def _laminate():
    return Laminate.from_angles([0] * 4, Ply(140e9, 10e9, 0.3, 5e9, 0.25e-3, density=1600))


def _grid():
    return np.linspace(0.0, 0.05, 6)


#: qualified name -> (callable, builder of (args, kwargs) of a minimal valid call). The
#: builders run inside the test, so collecting this module builds no model.
CALLS = {
    "resvib.solvers.simulate": (simulate, lambda: (
        (_chain_model(), {"z": 0.01}, 0.05, 0.01), {"method": "newmark", "gamma": 0.1})),
    "resvib.solvers.stepping.rk4": (stepping.rk4, lambda: (
        (_chain_model(), {"z": 0.01}, _grid()), {})),
    "resvib.solvers.newmark.newmark": (stepping.newmark, lambda: (
        (_chain_model(), {"z": 0.01}, _grid()), {"gamma": 0.1})),
    "resvib.solvers.stepping.cvodes": (stepping.cvodes, lambda: (
        (_chain_model(), {"z": 0.01}, _grid()), {"rtol": 1e-6})),
    "resvib.design.moving.move": (move, lambda: (
        (_chain_model(), 0.05, "[*,0,2t1h,2]"), {"method": "rk4", "dt": 0.01, "t_res": 0.1})),
    "resvib.control.continuous.closed_loop_statespace": (
        continuous.closed_loop_statespace, lambda: ((_chain_model(), (10.0, 5.0, 0.5)), {})),
    "resvib.control.placement.optimise_placement": (placement.optimise_placement, lambda: (
        (_short_beam(), (8.0, 0.5, 0.5)),
        {"criterion": "rms", "bounds": (0.2, 0.5), "grid": 3, "modes": 2, "t_end": 0.2,
         "tolerance": 1e-2})),
    "resvib.systems.link.Link.from_laminate": (Link.from_laminate, lambda: (
        (_laminate(), 0.02, 0.4), {"elements": 4})),
}

#: Where the minimal call needs a keyword of its own as well: the same call with the
#: method that takes no options must reject even a known option of another method.
EXACT_TAKES_NO_OPTIONS = {
    "resvib.solvers.simulate": (simulate, lambda: (
        (_chain_model(), {"z": 0.01}, 0.05, 0.01), {"method": "exact"})),
    "resvib.design.moving.move": (move, lambda: (
        (_chain_model(), 0.05, "[*,0,2t1h,2]"), {"method": "exact"})),
}


def _var_keyword_callables() -> set[str]:
    names = set()
    for kind, name, obj in public_objects():
        if kind in ("function", "method", "class") and any(
                p.kind is inspect.Parameter.VAR_KEYWORD for p in _signature(kind, obj)):
            names.add(name)
    return names


def test_every_var_keyword_callable_is_in_the_table():
    found = _var_keyword_callables()
    missing = sorted(found - set(CALLS))
    stale = sorted(set(CALLS) - found)
    assert not missing, f"public callables with ** but no entry in CALLS: {missing}"
    assert not stale, f"entries of CALLS that take no ** (or are not public): {stale}"


@pytest.mark.parametrize("name", sorted(CALLS))
def test_unknown_keyword_is_rejected_by_name(name):
    function, build = CALLS[name]
    args, kwargs = build()
    function(*args, **kwargs)  # the minimal call is valid
    with pytest.raises((ResvibError, TypeError), match=BOGUS):
        function(*args, **kwargs, **{BOGUS: 1})


@pytest.mark.parametrize("name", sorted(EXACT_TAKES_NO_OPTIONS))
def test_the_exact_method_rejects_integrator_options(name):
    function, build = EXACT_TAKES_NO_OPTIONS[name]
    args, kwargs = build()
    function(*args, **kwargs)
    with pytest.raises(ResvibError, match="gamma"):
        function(*args, **kwargs, gamma=0.1)
    with pytest.raises(ResvibError, match=BOGUS):
        function(*args, **kwargs, **{BOGUS: 1})
