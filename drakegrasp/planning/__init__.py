"""Limited Mobility Grasping: potential grasps, immobilization tests, quality, optimum.

Core layer: imports numpy, scipy and shapely only, never Drake.
"""

from drakegrasp.planning.planner import PLANNER_NAMES, plan, prepare
from drakegrasp.planning.result import FingerContact, Grasp, PlanResult

__all__ = ["plan", "prepare", "PLANNER_NAMES", "PlanResult", "Grasp", "FingerContact"]
