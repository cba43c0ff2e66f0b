"""armswarm: collision-free goal reaching and trajectory planning for redundant arms with DE and PSO."""

from .attached import Attached, robot_with
from .cartesian import CartesianPlan, plan_cartesian
from .control import ComputedTorque, Controller
from .errors import (
    ArmswarmError,
    ArmswarmWarning,
    InvalidInputError,
    OptionIgnoredWarning,
    RobotModelError,
    SceneError,
    UnknownChoiceError,
)
from .execution import Execution, simulate
from .goal import JointGoal
from .library import bundled_robots, load_robot, robot_catalogue, robot_names, robot_path
from .many import ManySolutions, solve_many
from .optim import OptimizeResult, minimize
from .planner import plan
from .problem import Problem, build_problem
from .result import Plan
from .robot import Robot
from .scenarios import load_scene, paper_scene
from .scene import Box, Capsule, Cylinder, Mesh, Obstacle, Prism, Scene, Sphere
from .settings import PlanSettings

__version__ = "0.1.0"

__all__ = [
    "ArmswarmError", "InvalidInputError", "RobotModelError", "SceneError", "UnknownChoiceError",
    "ArmswarmWarning", "OptionIgnoredWarning",
    "Robot", "load_robot", "robot_path", "bundled_robots", "robot_names", "robot_catalogue",
    "minimize", "OptimizeResult", "plan", "solve_many", "ManySolutions", "Plan", "JointGoal", "PlanSettings",
    "plan_cartesian", "CartesianPlan", "Attached", "robot_with",
    "Problem", "build_problem", "simulate", "Execution", "ComputedTorque", "Controller",
    "Box", "Capsule", "Cylinder", "Mesh", "Obstacle", "Prism", "Scene", "Sphere", "paper_scene", "load_scene",
]
