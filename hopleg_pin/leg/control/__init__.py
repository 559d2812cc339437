"""The control laws (3)-(9) of the paper, each a controller object with its torques and
their Jacobian side by side (crocoddyl's calc / calcDiff pairing), and the mode keys they
share with the hybrid system. Signs: MODEL_NOTES, tests/test_control.py."""

from .flight import FlightController
from .ground import GroundController, hip_rest_angle
from .modes import FLIGHT, is_stance, stance_contacts, stance_key, stance_signs

__all__ = ["FlightController", "GroundController", "hip_rest_angle", "FLIGHT", "is_stance",
           "stance_key", "stance_signs", "stance_contacts"]
