"""Robots as data (one folder each) and the MuJoCo models generated from them."""
from .description import ROBOTS, InvalidRobot, Robot, load  # noqa: F401
