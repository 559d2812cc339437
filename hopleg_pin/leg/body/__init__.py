"""Body layer: URDF, the Pinocchio model and the map to paper coordinates, the body's
energy, momentum and springs (each with its gradient), contact points and the ground."""
from .contact import ContactPoint, ContactSet, LegContact
from .coords import GAMMA_Q
from .ground import FLAT_GROUND, PlaneGround
from .leg import Leg, load_leg
from .urdf import JOINT_NAMES, POINT_FRAMES, urdf_from_body

__all__ = ["Leg", "load_leg", "GAMMA_Q", "JOINT_NAMES", "POINT_FRAMES", "urdf_from_body",
           "ContactPoint", "ContactSet", "LegContact", "PlaneGround", "FLAT_GROUND"]
