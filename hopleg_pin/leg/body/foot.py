"""The foot's contacts with the ground, from the parameters (beyond the paper, docs/beyond.md).

- :func:`ground_of`: the :class:`PlaneGround` of ``params.ground`` (a plane through the
  origin, inclined by ``ground.slope``; gravity stays along world -z: the plane is tilted,
  not the world, so the laws (3)-(9), which measure in world x and z, keep their meaning);
- :func:`contact_points`: the tiptoe A on that ground, and with ``contact.heel`` the heel
  (frame ``heel``, ``contact.heel_offset`` behind the ankle B along the foot) as a second
  unilateral contact that separates at once where it would have to pull
  (``release_pulling``: the ground cannot pull a heel down);
- :func:`add_heel_frame`: the ``heel`` frame on the foot link of a model.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .contact import PRIMARY, TIPTOE_FRAME, ContactPoint
from .ground import PlaneGround

__all__ = ["HEEL", "HEEL_FRAME", "ground_of", "contact_points", "add_heel_frame"]

#: name of the heel contact (events 'touchdown_heel', 'liftoff_heel') and of its frame
HEEL = "heel"
HEEL_FRAME = "heel"


def ground_of(params) -> PlaneGround:
    """The ground plane of ``params.ground``."""
    return PlaneGround(slope=params.ground.slope)


def contact_points(params) -> tuple[ContactPoint, ...]:
    """The contact points of ``params.contact`` on the ground of ``params.ground``: the
    tiptoe first (the primary contact), then the heel if ``contact.heel``."""
    g = ground_of(params)
    pts = [ContactPoint(PRIMARY, TIPTOE_FRAME, g)]
    if params.contact.heel:
        pts.append(ContactPoint(HEEL, HEEL_FRAME, g, release_pulling=True))
    return tuple(pts)


def add_heel_frame(model: pin.Model, offset: float) -> None:
    """Add the frame ``heel`` to ``model`` (before any Data is made from it): on the foot
    link, ``offset`` [m] behind the ankle B along the foot (B's frame has the foot's
    orientation, its -x axis pointing from A past B)."""
    if model.existFrame(HEEL_FRAME):
        return
    fb = model.frames[model.getFrameId("B")]
    place = fb.placement * pin.SE3(np.eye(3), np.array([-float(offset), 0.0, 0.0]))
    model.addFrame(pin.Frame(HEEL_FRAME, fb.parentJoint, fb.parentFrame, place,
                             pin.FrameType.OP_FRAME))
