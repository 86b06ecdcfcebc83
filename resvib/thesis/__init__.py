"""The thesis (Yavuz 2016) as data: published numbers and their reproductions.

Importing the package imports every reproduction module in thesis order, and each
registers its results with :mod:`.reproduce` (the registry knows none of them), so the
order of ``reproduce.ids()`` is the thesis order whatever module a caller imports first.
This room imports everything below it (systems, design, control, io, plot).
"""

# isort: off
# importing registers the reproductions, in this (thesis) order
from . import chain_results  # noqa: F401
from . import passive_results  # noqa: F401
from . import control_results  # noqa: F401
from . import beam_results  # noqa: F401
from . import cantilever_results  # noqa: F401
from . import link_results  # noqa: F401
from . import composite_results  # noqa: F401
from . import robot_results  # noqa: F401
# isort: on

__all__: list[str] = []
