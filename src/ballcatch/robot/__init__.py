"""The arm: parameters, forward/inverse kinematics, Jacobian, manipulability, reachability."""

from ballcatch.robot.arm import (
    ARMS,
    CYTON_3DOF,
    CYTON_3DOF_REALISTIC,
    CYTON_3DOF_RELAXED,
    CYTON_GAMMA_1500,
    RELAXED_SPEED_FACTOR,
    STANDARD_POSE,
    ArmModel,
    Joint,
    to_cyton_joints,
)
from ballcatch.robot.ik import (
    clik_solve,
    ik_all,
    ik_select,
    in_workspace_sphere,
    inverse_kinematics,
    reachable,
    within_limits,
)
from ballcatch.robot.kinematics import (
    Singularity,
    det_jacobian,
    forward,
    inverse_jacobian,
    jacobian,
    manipulability,
    manipulability_optimum,
    manipulability_pose,
    radial_reach,
    singularity,
)

__all__ = [
    "ARMS", "CYTON_3DOF", "CYTON_3DOF_REALISTIC", "CYTON_3DOF_RELAXED", "CYTON_GAMMA_1500",
    "RELAXED_SPEED_FACTOR", "STANDARD_POSE", "ArmModel", "Joint", "Singularity",
    "clik_solve", "det_jacobian", "forward", "ik_all", "ik_select", "in_workspace_sphere",
    "inverse_jacobian", "inverse_kinematics", "jacobian", "manipulability",
    "manipulability_optimum", "manipulability_pose", "radial_reach", "reachable",
    "singularity", "to_cyton_joints", "within_limits",
]


def poses(arm: ArmModel = CYTON_3DOF) -> dict:
    """Named start poses (rad): ``standard`` and ``manipulability``."""
    return {"standard": STANDARD_POSE.copy(), "manipulability": manipulability_pose(arm)}
