"""The URDFs say what the thesis's tables say, read back through Pinocchio."""

import math
import shutil

import numpy as np
import pinocchio as pin
import pytest

from tulip_qp.model import ModelError, load_robot, resolve_urdf


def body_inertia(robot, joint_name):
    return robot.model.inertias[robot.model.getJointId(joint_name)]


def joint_height(robot, joint_name):
    return robot.model.jointPlacements[robot.model.getJointId(joint_name)].translation[2]


def test_dipm_matches_table_7_1(dipm):
    legs, trunk = body_inertia(dipm, "ankle_pitch"), body_inertia(dipm, "hip_pitch")
    assert legs.mass == pytest.approx(6.48) and trunk.mass == pytest.approx(11.46)
    assert joint_height(dipm, "hip_pitch") == pytest.approx(0.595)
    assert legs.lever[2] == pytest.approx(0.298) and trunk.lever[2] == pytest.approx(0.250)
    assert legs.inertia[1, 1] == pytest.approx(0.10186) and trunk.inertia[1, 1] == pytest.approx(0.20518)
    assert dipm.mass_above_ankle == pytest.approx(17.94)


def test_tulip_matches_tables_2_1_and_2_2(tulip):
    lower, upper, trunk = (body_inertia(tulip, name) for name in ("ankle_pitch", "knee_pitch", "hip_pitch"))
    assert lower.mass == pytest.approx(2 * 1.10) and upper.mass == pytest.approx(2 * 2.14)
    assert trunk.mass == pytest.approx(11.46) and tulip.mass_above_ankle == pytest.approx(17.94)
    assert joint_height(tulip, "knee_pitch") == pytest.approx(0.320)
    assert joint_height(tulip, "hip_pitch") == pytest.approx(0.275)
    assert (lower.lever[2], upper.lever[2], trunk.lever[2]) == pytest.approx((0.15, 0.097, 0.225))
    assert lower.inertia[1, 1] == pytest.approx(2 * 0.00368) and upper.inertia[1, 1] == pytest.approx(2 * 0.01133)
    assert tulip.lower == pytest.approx([-math.pi / 3, 0.0, -math.pi / 3])
    assert tulip.upper == pytest.approx([math.pi / 3, 5 * math.pi / 6, math.pi / 3])
    assert tulip.effort_limit == pytest.approx([24.0, 24.0, 24.0])
    data = tulip.data()
    pin.framesForwardKinematics(tulip.model, data, np.zeros(3))
    push_height = data.oMf[tulip.frame_ids["push"]].translation[2] - data.oMi[tulip.trunk_joint].translation[2]
    assert push_height == pytest.approx(0.365)
    # Table 2-1's trunk length and total height live in the URDF only as the trunk's visual box
    visuals = pin.buildGeomFromUrdf(tulip.model, str(tulip.path), pin.GeometryType.VISUAL)
    box = visuals.geometryObjects[visuals.getGeometryId("trunk_0")]
    assert 2 * box.geometry.halfSide[2] == pytest.approx(0.499)
    top = data.oMi[tulip.trunk_joint].translation[2] + box.placement.translation[2] + box.geometry.halfSide[2]
    assert top == pytest.approx(1.094)


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_foot_edges_from_frames(name):
    robot = load_robot(name)
    assert robot.toe_x == pytest.approx(0.138) and robot.heel_x == pytest.approx(-0.048)
    assert robot.foot_middle_x == pytest.approx(0.045)


def test_positive_angle_tilts_backwards(dipm):
    """Sign convention of eq. (7-3): x = -l sin(phi); a positive ankle angle moves the CoM back."""
    data = dipm.data()
    forward = pin.centerOfMass(dipm.model, data, np.array([-0.1, 0.0]))[0]
    backward = pin.centerOfMass(dipm.model, data, np.array([0.1, 0.0]))[0]
    assert forward > 0 > backward


def edited_copy(tmp_path, old, new, name="robot.urdf"):
    text = open(load_robot("dipm").path).read()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def test_users_own_urdf_is_read_not_assumed(tmp_path):
    path = edited_copy(tmp_path, 'xyz="0.138 0 0"', 'xyz="0.200 0 0"')
    robot = load_robot(path)
    assert robot.toe_x == pytest.approx(0.200)
    assert robot.foot_middle_x == pytest.approx(0.076)


@pytest.mark.parametrize(
    "old, new, message",
    [
        ('<mass value="6.48"/>', '<mass value="-6.48"/>', "link 'legs' has non-positive mass -6.48"),
        ('<mass value="6.48"/>', '<mass value="nan"/>', "link 'legs' <mass value> nan is not finite"),
        ('<mass value="6.48"/>', '<mass value="heavy"/>', "link 'legs' <mass value> 'heavy' is not a number"),
        ('iyy="0.10186"', 'iyy="nan"', "link 'legs' <inertia iyy> nan is not finite"),
        ('iyy="0.10186"', 'iyy="-0.1"', "link 'legs' has negative inertia iyy = -0.1"),
        ('effort="24"', 'effort="inf"', "<limit effort> inf is not finite"),
        ('effort="24"', 'effort="0"', "non-positive effort limit 0.0"),
        ('velocity="10"', 'velocity="-1"', "non-positive velocity limit -1.0"),
        ('"toe"/>', '"tip"/>', "required frame 'toe' not found"),
        ('name="hip_pitch"', 'name="waist"', "required joint 'hip_pitch' not found"),
        ('effort="24"', 'effortx="24"', "lacks attribute 'effort'"),
        ("</robot>", "</robt>", "malformed XML"),
    ],
)
def test_bad_urdf_gives_clear_error(tmp_path, old, new, message):
    path = edited_copy(tmp_path, old, new)
    with pytest.raises(ModelError, match=message) as error:
        load_robot(path)
    assert str(path) in str(error.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ModelError, match="no_such.urdf"):
        load_robot(tmp_path / "no_such.urdf")


def test_packaged_urdf_copied_elsewhere_still_loads(tmp_path):
    target = tmp_path / "copy.urdf"
    shutil.copy(load_robot("tulip").path, target)
    assert load_robot(target).knee is not None


@pytest.mark.parametrize("attribute", ['xyz="nan 0 0"', 'rpy="0 inf 0"'])
def test_a_pose_that_is_not_finite_is_named_before_pinocchio_parses_it(tmp_path, capfd, attribute):
    """urdfdom printed six ``Error:`` lines of its own on stderr before the one-line error."""
    text = resolve_urdf("dipm").read_text()
    key = attribute.split("=")[0]
    start = text.index(f'{key}="')
    end = text.index('"', start + len(key) + 2)
    broken = tmp_path / "broken.urdf"
    broken.write_text(text[:start] + attribute + text[end + 1 :])
    with pytest.raises(ModelError, match=f"<origin {key}>.*not finite"):
        load_robot(broken)
    assert "Error:" not in capfd.readouterr().err
