"""Robot models as data and their CasADi kinematics and dynamics."""

from .arms import panda_arm, paper_arm
from .model import Body, Capsule, Joint, Node, NodeSphere, Placement, RobotModel, modified_dh
from .urdf import URDFError, load_urdf

__all__ = [
    "Body",
    "Capsule",
    "Joint",
    "Node",
    "NodeSphere",
    "Placement",
    "RobotModel",
    "URDFError",
    "load_urdf",
    "modified_dh",
    "panda_arm",
    "paper_arm",
]
