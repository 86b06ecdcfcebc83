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
"""

from .design import move, sweep
from .errors import ResvibError, ResvibWarning
from .io import load_system
from .model import LinearModel, coordinate_weights
from .modes import ModalResult
from .response import Response
from .solvers import simulate
from .systems.beam import Beam, BeamMass, BeamSpring
from .systems.chain import Chain
from .systems.frame import PlanarFrame, Section, rayleigh_coefficients
from .systems.frame3d import Frame3D, Section3D
from .systems.link import Link, Payload

__all__ = ["Beam", "BeamMass", "BeamSpring", "Chain", "Frame3D", "LinearModel", "Link",
           "ModalResult", "Payload", "PlanarFrame", "ResvibError", "ResvibWarning", "Response",
           "Section", "Section3D", "coordinate_weights", "load_system", "move",
           "rayleigh_coefficients", "simulate", "sweep"]
__version__ = "0.1.0"
