"""Limited Mobility Grasping: potential grasps, immobilization tests, quality, optimum.

Core layer: imports numpy, scipy and shapely only, never Drake.
"""

from drakegrasp.planning.planner import PLANNER_NAMES, plan, prepare, ranked_grasps
from drakegrasp.planning.result import FingerContact, Grasp, PlanResult

__all__ = ["plan", "prepare", "ranked_grasps", "PLANNER_NAMES", "PlanResult", "Grasp", "FingerContact"]
