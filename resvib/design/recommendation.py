"""Reserved: the recommendation, the one move of a design table to use and why.

Issue 18 reserves this room in the design package, at the design package's layer; it
holds nothing yet. It will rank the rows of :func:`resvib.design.design` by the residual,
the time added and the robustness the engine (:mod:`resvib.design.engine`) computes.
"""

__all__: list[str] = []
