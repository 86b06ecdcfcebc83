"""resvib: residual vibration control of flexible machines moved by velocity profiles.

The public API. Models are :class:`LinearModel` objects built by the system
builders (:class:`Chain`, :class:`Beam`, :class:`PlanarFrame`, :class:`Link`);
everything else (profiles, integrators, metrics, sweeps, control) works on any
LinearModel. Submodules: ``motion``, ``simulate``, ``stepping``, ``modal``, ``metrics``,
``design``, ``feedback``, ``cantilever``, ``link_control``, ``laminate``, ``io``.
"""

from .errors import ResvibError
from .model import LinearModel, ModalResult
from .systems.beam import Beam, BeamMass, BeamSpring
from .systems.chain import Chain, feedback_weights
from .systems.frame import PlanarFrame, Section, rayleigh_coefficients
from .systems.link import Link, Payload

__all__ = ["Beam", "BeamMass", "BeamSpring", "Chain", "LinearModel", "Link", "ModalResult",
           "Payload", "PlanarFrame", "ResvibError", "Section", "feedback_weights",
           "rayleigh_coefficients"]
__version__ = "0.1.0"
