"""Scene parsing (seed 002 §III.A): from an RGB-D view to the table plane and the objects on
it as shape primitives. This module gathers the parts: ``types`` (what to look for and
what was found), ``plane`` (RANSAC, refinement, walls), ``segment`` (clusters, splitting
touching objects, ``parse``), ``fitting`` (primitives and estimates), ``occupancy`` (the
obstacle field, a debug image).

Only sensor data enter: the depth image, the camera's calibrated pose, and the robot's own
joint positions (to drop the points on the robot itself).
"""

from autograsp.perception.fitting import fit_shapes, refit
from autograsp.perception.occupancy import debug_image, obstacle_field
from autograsp.perception.plane import find_plane, find_walls, plane_frame, refine_plane
from autograsp.perception.segment import parse, split_touching
from autograsp.perception.types import (
    SHAPES,
    ObjectEstimate,
    ParseResult,
    Plane,
    SceneDescription,
    ShapeSpec,
    load_description,
)

__all__ = ["SHAPES", "ObjectEstimate", "ParseResult", "Plane", "SceneDescription", "ShapeSpec", "debug_image",
           "find_plane", "find_walls", "fit_shapes", "load_description", "obstacle_field", "parse", "plane_frame",
           "refine_plane", "refit", "split_touching"]
