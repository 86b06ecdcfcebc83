"""resvib: residual vibration control of flexible machines moved by velocity profiles.

The public API. Models are :class:`LinearModel` objects built by the system
builders (:class:`Chain`, :class:`Beam`, :class:`PlanarFrame`, :class:`Link`,
:class:`Frame3D`) or read from a model file (:func:`load_system`);
everything else works on any LinearModel: profiles and the thesis notation
(:mod:`resvib.motion`), the solvers (:func:`simulate`, :mod:`resvib.solvers`), residual
and step metrics (:mod:`resvib.metrics`), moves and sweeps for any system
(:mod:`resvib.design`), control (:mod:`resvib.control`: PID, the sampled loop, the
continuous loop, tuning, LQR, placement), calibration (:mod:`resvib.calibrate`) and model
files (:mod:`resvib.io`).

The top level is lazy (PEP 562): ``import resvib`` loads nothing but this file, and each
name below, or a subpackage such as ``resvib.control``, is imported when it is first
used, so that ``resvib --version`` starts without NumPy and a command loads only what it
uses.
"""

from __future__ import annotations

import importlib
import importlib.util

__all__ = ["Beam", "BeamMass", "BeamSpring", "Chain", "Frame3D", "LinearModel", "Link",
           "ModalResult", "Payload", "PlanarFrame", "ResvibError", "ResvibWarning", "Response",
           "Section", "Section3D", "coordinate_weights", "load_system", "move",
           "rayleigh_coefficients", "simulate", "sweep"]
__version__ = "0.1.0"

#: Each public name -> the module that defines it (imported on first use).
_HOMES = {
    "Beam": "systems.beam", "BeamMass": "systems.beam", "BeamSpring": "systems.beam",
    "Chain": "systems.chain", "Frame3D": "systems.frame3d", "Section3D": "systems.frame3d_members",
    "LinearModel": "model", "coordinate_weights": "model", "Link": "systems.link",
    "Payload": "systems.link", "ModalResult": "modes", "PlanarFrame": "systems.frame",
    "Section": "systems.frame_elements", "rayleigh_coefficients": "systems.frame",
    "ResvibError": "errors", "ResvibWarning": "errors", "Response": "response",
    "load_system": "io", "move": "design",
    "sweep": "design", "simulate": "solvers",
}


def __getattr__(name: str):
    """A public name or a subpackage of resvib, imported when first asked for (PEP 562).

    Parameters
    ----------
    name : str
        A name of ``__all__``, or a module of the package (``control``, ``io``, ...).

    Returns
    -------
    object
        The name's object (then kept here: the next access is an ordinary attribute).

    Raises
    ------
    AttributeError
        For any other name.
    """
    home = _HOMES.get(name)
    if home is not None:
        value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}"):
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
