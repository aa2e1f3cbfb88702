"""The picture of a fall: rigid tipping about the foot edge (tulip_qp.viz.fall)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.model import load_robot
from tulip_qp.viz.fall import rotation_about_edge, tipping_motion

ROBOT = load_robot("dipm")


def com(q):
    data = ROBOT.data()
    pin.centerOfMass(ROBOT.model, data, q)
    return np.array(data.com[0])


def test_robot_leaning_past_the_toe_falls_forward_to_the_ground():
    q = np.array([-0.35, 0.0])  # leaning forward: the CoM is ahead of the toe
    assert com(q)[0] > ROBOT.toe_x
    motion = tipping_motion(ROBOT, q, np.zeros(2), icp_x=ROBOT.toe_x + 0.1, duration=2.0)
    assert motion.pivot_x == ROBOT.toe_x
    assert np.all(np.diff(motion.theta) >= 0.0)
    # it ends lying: the CoM, turned with the body about the toe, is down at the sole
    final = motion.transform(2.0) @ np.append(com(q), 1.0)
    assert final[2] <= ROBOT.sole_z + 0.02


def test_balanced_robot_at_rest_does_not_tip():
    q = np.zeros(2)
    motion = tipping_motion(ROBOT, q, np.zeros(2), icp_x=com(q)[0], duration=1.0)
    np.testing.assert_allclose(motion.theta, 0.0)


def test_backward_fall_turns_about_the_heel():
    q = np.array([0.3, 0.0])
    motion = tipping_motion(ROBOT, q, np.zeros(2), icp_x=ROBOT.heel_x - 0.05, duration=1.0)
    assert motion.pivot_x == ROBOT.heel_x and motion.theta[-1] < -0.1


@settings(max_examples=25, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-0.2, 0.2), st.floats(0.0, 0.1))
def test_rotation_about_edge_keeps_the_edge_fixed(theta, pivot_x, pivot_z):
    matrix = rotation_about_edge(theta, pivot_x, pivot_z)
    np.testing.assert_allclose(matrix @ [pivot_x, 0.3, pivot_z, 1.0], [pivot_x, 0.3, pivot_z, 1.0], atol=1e-12)
    np.testing.assert_allclose(matrix[:3, :3] @ matrix[:3, :3].T, np.eye(3), atol=1e-12)
    # positive angles tip the top forward (+x)
    top_x = (matrix @ [pivot_x, 0.0, pivot_z + 1.0, 1.0])[0]
    np.testing.assert_allclose(top_x - pivot_x, math.sin(theta), atol=1e-12)


def test_free_foot_tips_about_the_world_edge_it_stands_on():
    q = np.array([-0.35, 0.0])
    pitch = 0.2  # toe down: the foot turned about its toe, which stays on the ground at x = toe_x
    foot_q = np.array([ROBOT.toe_x * (1.0 - math.cos(pitch)), ROBOT.toe_x * math.sin(pitch), pitch])
    # the ICP behind the heel does not matter once the foot has tipped: it tips over the toe
    motion = tipping_motion(ROBOT, q, np.zeros(2), icp_x=-1.0, duration=2.0, foot_q=foot_q, foot_v=np.zeros(3))
    assert motion.edge == "toe"
    np.testing.assert_allclose([motion.pivot_x, motion.pivot_z], [ROBOT.toe_x, ROBOT.sole_z], atol=1e-12)
    assert np.all(np.diff(motion.theta) >= 0.0) and motion.theta[-1] > 0.5
    # a flat free foot at rest follows the ICP, as the fixed foot does
    flat = tipping_motion(ROBOT, q, np.zeros(2), icp_x=ROBOT.heel_x - 0.05, foot_q=np.zeros(3), foot_v=np.zeros(3))
    assert flat.edge == "heel" and flat.pivot_x == pytest.approx(ROBOT.heel_x)
