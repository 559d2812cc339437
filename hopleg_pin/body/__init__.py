"""Body layer: URDF, the Pinocchio model and the map to paper coordinates."""
from .leg import GAMMA_Q, Leg, load_leg
from .urdf import JOINT_NAMES, POINT_FRAMES, urdf_from_body

__all__ = ["Leg", "load_leg", "GAMMA_Q", "JOINT_NAMES", "POINT_FRAMES", "urdf_from_body"]
