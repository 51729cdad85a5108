"""The Cyton URDF against the 3-DOF kinematics, through an independent URDF implementation."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yourdfpy

from ballcatch.robot import (
    CYTON_3DOF,
    CYTON_GAMMA_1500,
    forward,
    manipulability_pose,
    to_cyton_joints,
)
from ballcatch.robot.arm import CATCHING_JOINTS
from ballcatch.ros.robot_description import cyton_urdf, joint_names, urdf_path


@pytest.fixture(scope="module")
def urdf():
    return yourdfpy.URDF.load(str(urdf_path()), build_scene_graph=True, load_meshes=False)


def test_shipped_file_is_the_generated_text():
    assert urdf_path().read_text() == cyton_urdf()


def test_seven_revolute_joints_with_the_cyton_table(urdf):
    assert urdf.actuated_joint_names == list(joint_names())
    assert [j.name for j in CYTON_GAMMA_1500] == list(joint_names())
    for spec in CYTON_GAMMA_1500:
        joint = urdf.joint_map[spec.name]
        assert joint.type == "revolute"
        assert joint.limit.lower == spec.lower and joint.limit.upper == spec.upper
        assert joint.limit.velocity == spec.max_speed
    assert {"world", "base_link", "end_effector"} <= set(urdf.link_map)


def test_catching_joints_limits_are_the_3dof_limits(urdf):
    for k, j in enumerate(CATCHING_JOINTS):
        joint = urdf.joint_map[joint_names()[j]]
        assert (joint.limit.lower, joint.limit.upper) == pytest.approx(
            (CYTON_3DOF.q_min[k], CYTON_3DOF.q_max[k]), abs=1e-15)
        assert joint.limit.velocity == pytest.approx(CYTON_3DOF.max_speed[k], abs=1e-15)


def test_urdf_fk_equals_3dof_fk(urdf):
    rng = np.random.default_rng(20240601)
    qs = np.concatenate((
        rng.uniform(CYTON_3DOF.q_min, CYTON_3DOF.q_max, size=(300, 3)),
        [[0.0, 0.0, 0.0], [0.0, -10 * np.pi / 180, -30 * np.pi / 180],
         manipulability_pose(CYTON_3DOF)],
    ))
    expected = forward(CYTON_3DOF, qs)
    got = np.empty_like(expected)
    for i, q in enumerate(qs):
        urdf.update_cfg(to_cyton_joints(q))
        got[i] = urdf.get_transform("end_effector", "base_link")[:3, 3]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    # straight up at q = 0; negative q2 leans towards +y (the thrower)
    np.testing.assert_allclose(got[300], [0, 0, CYTON_3DOF.L1 + CYTON_3DOF.reach], atol=1e-12)
    assert got[301, 1] > 0


def test_held_joints_move_the_end_effector(urdf):
    # the held joints are real joints: moving one changes the tip (unless it is the roll
    # about the forearm's own axis, which the tip lies on)
    q7 = to_cyton_joints(np.array([0.2, -0.4, -0.9]))
    urdf.update_cfg(q7)
    ref = urdf.get_transform("end_effector", "base_link")[:3, 3]
    moved = []
    for j in (2, 4, 5, 6):
        q = q7.copy()
        q[j] += 0.3
        urdf.update_cfg(q)
        moved.append(np.linalg.norm(urdf.get_transform("end_effector", "base_link")[:3, 3] - ref))
    assert moved[0] > 1e-3 and moved[1] > 1e-3 and moved[2] > 1e-3
    assert moved[3] < 1e-12


def test_visual_geometry_is_simple_cylinders_and_spheres():
    root = ET.fromstring(cyton_urdf())
    shapes = {g[0].tag for g in root.iter("geometry")}
    assert shapes == {"cylinder", "sphere"}
    assert len(root.findall("link")) == 10  # world, base_link, 7 joint links, end_effector
