"""The QP's settings derived from the declared hardware (tulip_qp.qp.hardware_settings): the rules, on both URDFs."""

import json
import math

import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tulip_qp.cli import main
from tulip_qp.controllers import make_controller
from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.model import load_robot
from tulip_qp.posture import nominal_posture
from tulip_qp.qp.hardware_settings import DeclaredHardware, derive_settings
from tulip_qp.qp.settings import QpSettings

ROBOTS = {name: load_robot(name) for name in ("dipm", "tulip")}


def _omega(robot) -> float:
    """sqrt(g / z_G) of the standing posture, from Pinocchio's CoM."""
    com = pin.centerOfMass(robot.model, robot.model.createData(), nominal_posture(robot))
    return math.sqrt(9.81 / (com[2] - robot.sole_z))


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_nothing_declared_changes_nothing(name):
    settings, reasons = derive_settings(ROBOTS[name], QpSettings(), DeclaredHardware())
    assert settings == QpSettings() and reasons == []
    controller = make_controller("qp", ROBOTS[name], hardware=DeclaredHardware())
    assert controller.gains == QpSettings() and controller.observer is not None


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_series_elastic_actuators_cap_the_icp_loop_below_their_torque_loop(name):
    """k omega_0 <= 2 pi f_tau / 2: 9.8 on both robots with the fitted 12.2 Hz; the torque-rate rows from k_s
    and w_max; the sensing settings untouched."""
    robot = ROBOTS[name]
    settings, reasons = derive_settings(robot, QpSettings(), DeclaredHardware("sea"))
    assert settings.icp_gain == pytest.approx(2 * math.pi * 12.2 / (2 * _omega(robot)), rel=1e-3)
    assert 9.5 < settings.icp_gain < 10.0
    assert settings.torque_rate == (150.0, 1.67, 0.01)
    assert settings.observe_push and settings.acceleration_noise is None
    assert [reason.name for reason in reasons] == ["icp_gain", "torque_rate"]


@given(bandwidth=st.floats(0.5, 200.0), stiffness=st.floats(10.0, 1e4), gain=st.floats(1.0, 50.0))
def test_the_declaration_only_lowers_the_gain_and_keeps_a_users_rows(bandwidth, stiffness, gain):
    """Whatever the actuator: the ICP loop is never faster than half its torque loop, a user's lower gain stands,
    and so do a user's own torque-rate rows."""
    robot = ROBOTS["tulip"]
    sea = SeaParameters(spring_stiffness=stiffness, torque_bandwidth=bandwidth)
    own = (1.0, 2.0, 0.02)
    settings, _ = derive_settings(robot, QpSettings(icp_gain=gain, torque_rate=own), DeclaredHardware("sea", sea=sea))
    assert settings.icp_gain <= gain
    assert settings.icp_gain * _omega(robot) <= math.pi * bandwidth * (1 + 1e-9)
    assert settings.icp_gain == gain or settings.icp_gain * _omega(robot) == pytest.approx(math.pi * bandwidth)
    assert settings.torque_rate == own


def test_quantised_encoders_filter_the_velocities_and_drop_the_observer():
    controller = make_controller("qp", ROBOTS["tulip"], hardware=DeclaredHardware(sensing="thesis"))
    assert controller.gains.acceleration_noise == 1.0 and controller.velocity_estimator is not None
    assert controller.observer is None and controller.gains.icp_gain == QpSettings().icp_gain
    mpc = make_controller("mpc", ROBOTS["tulip"], hardware=DeclaredHardware("sea", "thesis"))
    assert mpc.qp.observer is None and mpc.qp.gains.icp_gain < 10.0


def test_the_experiment_declares_what_it_simulates():
    search = job("tulip", "qp", Effects.all(), "mujoco")
    assert dict(search.controller_options)["hardware"] == DeclaredHardware("sea", "thesis")
    assert dict(job("tulip", "qp", Effects(foot=True)).controller_options)["hardware"] == DeclaredHardware()
    assert job("tulip", "qp", Effects.all(), derived=False).controller_options == ()


def test_info_prints_the_derived_settings(capsys):
    assert main(["info", "--model", "tulip", "--actuator", "sea", "--sensing", "thesis", "--json", "-"]) == 0
    derived = {item["setting"]: item["value"] for item in json.loads(capsys.readouterr().out)["qp_derived"]}
    assert set(derived) == {"icp_gain", "torque_rate", "acceleration_noise", "observe_push"}
    assert 9.5 < derived["icp_gain"] < 10.0 and derived["observe_push"] is False


def test_a_bad_declaration_is_named():
    with pytest.raises(ValueError, match="actuator"):
        DeclaredHardware("hydraulic")
    with pytest.raises(ValueError, match="sensing"):
        DeclaredHardware(sensing="perfect")
    with pytest.raises(ValueError, match="SeaParameters"):
        DeclaredHardware("sea", sea=150.0)


def test_the_command_line_declares_its_actuator_and_sensing():
    """``simulate`` and ``sweep`` hand ``--actuator``/``--sensing`` to the QP-based controllers; nothing declared
    adds no option (the stored brackets' keys stay as they were)."""
    from tulip_qp.cli import _controller_options, build_parser

    parser = build_parser()
    for command in ("simulate", "sweep"):
        declared = parser.parse_args([command, "--actuator", "sea", "--sensing", "thesis"])
        assert _controller_options(declared, "qp")["hardware"] == DeclaredHardware("sea", "thesis")
        assert _controller_options(declared, "mpc")["hardware"] == DeclaredHardware("sea", "thesis")
        assert "hardware" not in _controller_options(declared, "vmc-hip-ankle")
        assert _controller_options(parser.parse_args([command]), "qp") == {"solver": "daqp"}
