"""Build-time symbolic derivations (SymPy). Run with ``python -m derive OUTDIR``.

Nothing in this package is imported at run time: it writes plain Python
modules into ``generated/`` that the runtime package imports as
``resvib.generated``.
"""
