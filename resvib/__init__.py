"""resvib: residual vibration control of flexible machines moved by velocity profiles.

The public API. Models are :class:`LinearModel` objects built by the system
builders (:class:`Chain`, ...); everything else works on any LinearModel.
"""

from .errors import ResvibError
from .model import LinearModel, ModalResult
from .systems.chain import Chain, feedback_weights

__all__ = ["Chain", "LinearModel", "ModalResult", "ResvibError", "feedback_weights"]
__version__ = "0.1.0"
