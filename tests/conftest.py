"""Shared fixtures: the built-in models, loaded once per test session from their files.

The thesis systems are the canonical sample systems of the tests (as sympy.physics.
mechanics' ``models.py``): nothing here types their numbers again.

The session runs with one BLAS/OpenMP thread (unless the environment names a number), as
the golden copy is computed: the tests' matrices are small, and on a shared two-core
machine a second OpenBLAS thread only spins (measured: the same suite took ~100 s more CPU
with it). The variables reach the processes the tests start; ``threadpool_limits`` covers a
BLAS that a plugin loaded before this file.
"""

from __future__ import annotations

import dataclasses
import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import pytest  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from resvib import Beam, Chain, LinearModel, Link  # noqa: E402
from resvib.io import load_system  # noqa: E402

#: One BLAS thread for the session in the libraries already loaded (kept, never restored).
_ONE_THREAD = threadpool_limits(limits=int(os.environ["OPENBLAS_NUM_THREADS"]))


@pytest.fixture(scope="session")
def thesis_chain() -> Chain:
    """The 4-DOF base-excited chain of thesis Figure 2.1 (built-in ``thesis-chain``)."""
    return load_system("thesis-chain")


@pytest.fixture(scope="session")
def undamped_chain(thesis_chain) -> Chain:
    """The same chain with every damper removed (Table 2.5)."""
    return dataclasses.replace(thesis_chain, dampers=(0.0,) * thesis_chain.n)


@pytest.fixture(scope="session")
def thesis_model(thesis_chain) -> LinearModel:
    """The thesis chain's LinearModel (input ``z``, outputs ``x1 ... x4``)."""
    return thesis_chain.linear_model()


@pytest.fixture(scope="session")
def thesis_beam() -> Beam:
    """The aluminium cantilever of Table 2.6 (built-in ``thesis-cantilever``)."""
    return load_system("thesis-cantilever")


@pytest.fixture(scope="session")
def steel_link() -> Link:
    """The rotating steel link of Table 2.10 (built-in ``thesis-steel-link``)."""
    return load_system("thesis-steel-link")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items) -> None:
    """One ``xdist_group`` per test file, and one for every file that uses the shared
    reproductions, so that ``pytest -n 2 --dist loadgroup`` (``make test``) computes every
    reproduction once.

    :func:`tests.golden.reproduction` caches each reproduction per process; under
    ``--dist loadfile`` tests/test_golden.py and tests/test_reproductions.py usually ran on
    different workers and computed every reproduction twice (~120-150 s of CPU). Here a
    file that imports :mod:`tests.golden` (and so may call the cache), or that says
    ``SHARES_REPRODUCTIONS = True`` (it uses a per-process cache of resvib.thesis that a
    reproduction fills too, e.g. the tuned gains of section-2.4-tuning), joins the group
    ``reproductions``: one worker runs them all, as one process does without xdist. Every
    other file is a group of its own, which is what ``--dist loadfile`` did (a file's
    module fixtures computed once). Without xdist the marks do nothing.
    """
    from . import golden

    for item in items:
        module = getattr(item, "module", None)
        shared = module is not None and (getattr(module, "golden", None) is golden
                                         or getattr(module, "SHARES_REPRODUCTIONS", False))
        group = "reproductions" if shared else item.nodeid.split("::", 1)[0]
        item.add_marker(pytest.mark.xdist_group(group))
