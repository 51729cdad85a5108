"""Conversions between ROS 1 messages and arrays (imports rospy's message classes).

Arrays: positions ``(3,)`` or ``(N, 3)`` in m, world frame unless ``frame_id``
says otherwise; joint vectors ``(3,)`` = (q1, q2, q3) of the catching arm in rad
(SPEC §3.2), mapped to the 7 Cyton joints with the 4 unused ones held at 0.
"""

from __future__ import annotations

import numpy as np
import rospy
from geometry_msgs.msg import Point, PointStamped, Pose, PoseStamped, Quaternion
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ballcatch.robot import to_cyton_joints
from ballcatch.robot.arm import CATCHING_JOINTS
from ballcatch.ros.robot_description import joint_names
from ballcatch.ros.topics import WORLD_FRAME

BALL_RGBA = (1.0, 1.0, 1.0, 1.0)
TRAJECTORY_RGBA = (0.2, 0.6, 1.0, 0.8)
CATCH_RGBA = (0.0, 1.0, 0.0, 1.0)


def _header(stamp: rospy.Time | None, frame_id: str) -> Header:
    return Header(stamp=stamp if stamp is not None else rospy.Time.now(), frame_id=frame_id)


def _point(p) -> Point:
    x, y, z = (float(v) for v in np.asarray(p, dtype=float).reshape(3))
    return Point(x=x, y=y, z=z)


def joint_state(q, qd=None, stamp: rospy.Time | None = None) -> JointState:
    """JointState of the 7 Cyton joints for 3-DOF ``q`` ``(3,)`` rad (``qd`` ``(3,)`` rad/s)."""
    msg = JointState(header=_header(stamp, ""), name=list(joint_names()))
    msg.position = to_cyton_joints(np.asarray(q, dtype=float).reshape(3)).tolist()
    if qd is not None:
        msg.velocity = to_cyton_joints(np.asarray(qd, dtype=float).reshape(3)).tolist()
    return msg


def q_from_joint_state(msg: JointState) -> np.ndarray:
    """3-DOF ``q`` ``(3,)`` rad from a JointState naming the Cyton joints (any order)."""
    names = joint_names()
    index = {n: i for i, n in enumerate(msg.name)}
    missing = [names[j] for j in CATCHING_JOINTS if names[j] not in index]
    if missing or len(msg.position) != len(msg.name):
        raise ValueError(f"JointState lacks positions of {missing or 'some joints'}")
    return np.array([msg.position[index[names[j]]] for j in CATCHING_JOINTS])


def point_stamped(p, stamp: rospy.Time | None = None, frame_id: str = WORLD_FRAME) -> PointStamped:
    return PointStamped(header=_header(stamp, frame_id), point=_point(p))


def pose_stamped(p, stamp: rospy.Time | None = None, frame_id: str = WORLD_FRAME) -> PoseStamped:
    """A PoseStamped at ``p`` with identity orientation (hand orientation is ignored)."""
    return PoseStamped(header=_header(stamp, frame_id),
                       pose=Pose(position=_point(p), orientation=Quaternion(w=1.0)))


def position_from_msg(msg) -> tuple[float, np.ndarray]:
    """(stamp s, position ``(3,)`` m) of a PointStamped or PoseStamped."""
    p = msg.point if isinstance(msg, PointStamped) else msg.pose.position
    return msg.header.stamp.to_sec(), np.array([p.x, p.y, p.z])


def _color(rgba) -> ColorRGBA:
    r, g, b, a = rgba
    return ColorRGBA(r=r, g=g, b=b, a=a)


def sphere_marker(p, radius: float, rgba, stamp: rospy.Time | None = None,
                  frame_id: str = WORLD_FRAME, ns: str = "ball", marker_id: int = 0) -> Marker:
    """A sphere of ``radius`` m at ``p`` ``(3,)`` m."""
    m = Marker(header=_header(stamp, frame_id), ns=ns, id=marker_id, type=Marker.SPHERE,
               action=Marker.ADD)
    m.pose = Pose(position=_point(p), orientation=Quaternion(w=1.0))
    m.scale.x = m.scale.y = m.scale.z = 2.0 * radius
    m.color = _color(rgba)
    return m


def ball_marker(p, radius: float = 0.035, stamp: rospy.Time | None = None,
                frame_id: str = WORLD_FRAME) -> Marker:
    """The /ball3D marker: the ball at ``p`` ``(3,)`` m."""
    return sphere_marker(p, radius, BALL_RGBA, stamp, frame_id, ns="ball")


def trajectory_markers(points, catch_point=None, stamp: rospy.Time | None = None,
                       frame_id: str = WORLD_FRAME, radius: float = 0.015) -> MarkerArray:
    """Predicted trajectory ``points`` ``(N, 3)`` m as small spheres, and the catch point
    ``(3,)`` (if any) as a larger green sphere; earlier markers of these namespaces are cleared."""
    stamp = stamp if stamp is not None else rospy.Time.now()
    clear = Marker(header=_header(stamp, frame_id), action=Marker.DELETEALL)
    spheres = Marker(header=_header(stamp, frame_id), ns="trajectory", id=0,
                     type=Marker.SPHERE_LIST, action=Marker.ADD)
    spheres.pose.orientation.w = 1.0
    spheres.scale.x = spheres.scale.y = spheres.scale.z = 2.0 * radius
    spheres.color = _color(TRAJECTORY_RGBA)
    spheres.points = [_point(p) for p in np.asarray(points, dtype=float).reshape(-1, 3)]
    markers = [clear, spheres]
    if catch_point is not None:
        markers.append(sphere_marker(catch_point, 2.5 * radius, CATCH_RGBA, stamp, frame_id,
                                     ns="catch_point"))
    return MarkerArray(markers=markers)
