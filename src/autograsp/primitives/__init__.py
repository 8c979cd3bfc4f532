"""Motion primitives (seed 001 §3.5.3): small closed-loop routines with a timeout that
return an ``Outcome`` with a reason and telemetry. They drive a ``Robot``."""

from autograsp.primitives.cartesian_force import apply_force
from autograsp.primitives.cartesian_motion import move_linear, move_straight
from autograsp.primitives.fingers import finger_force, open_fingers
from autograsp.primitives.force_grasp import force_grasp
from autograsp.primitives.gain_schedule import schedule_gains
from autograsp.primitives.joint_motion import follow
from autograsp.primitives.poke import poke
from autograsp.primitives.robot import Robot
from autograsp.primitives.task_frame import set_task_frame
from autograsp.primitives.transport import lift, place, retreat, transport

__all__ = ["Robot", "apply_force", "finger_force", "follow", "force_grasp", "lift", "move_linear", "move_straight", "open_fingers",
           "place", "poke", "retreat", "schedule_gains", "set_task_frame", "transport"]
