"""The experiment-grade simulation as a whole: actuators, sensing and the rod inside the run loop."""

import math

import numpy as np
import pytest

from tulip_qp.controllers import make_controller
from tulip_qp.experiment import Effects, experiment_jobs, format_tables, job
from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.hardware.rod import DisturbanceRod, RodParameters
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator
from tulip_qp.sweep import Evaluator, SweepJob

COUNT = 2.0 * math.pi / 7500


class Recording:
    """Wraps a controller and keeps what it was given."""

    def __init__(self, inner):
        self.inner, self.seen = inner, []
        self.name = inner.name

    @property
    def status(self):
        return self.inner.status

    @property
    def icp_desired(self):
        return self.inner.icp_desired

    def reset(self):
        self.inner.reset()
        self.seen = []

    def __call__(self, q, v, **options):
        self.seen.append((q.copy(), v.copy(), options.get("torque")))
        return self.inner(q, v, **options)


def _evaluator(controller, effects, **options):
    search = job("tulip", controller, effects)
    evaluator = Evaluator(search)
    if options:
        evaluator.controller = make_controller(controller, evaluator.robot, **options)
    return search, evaluator


def test_sea_torque_lags_the_command_and_its_rate_is_bounded_by_the_motor_speed(tulip):
    _, evaluator = _evaluator("vmc-hip-ankle", Effects(sea=True))
    log = evaluator.simulator.run(evaluator.controller, GaussianPush.from_impulse(4.0), evaluator.q0, duration=0.6)
    parameters = SeaParameters()
    # the applied torque trails the command during the push (the ankle first of all) ...
    assert np.max(np.abs(log.tau_command[:, 0] - log.tau_applied[:, 0])) > 2.0
    # ... and the spring torque cannot change faster than k_s (w_max + |qdot|), except where the fixed
    # foot's CoP limit clipped the ankle torque (the foot, not the actuator, then sets it)
    rate = np.abs(np.diff(log.tau_applied, axis=0)) / 1e-3
    bound = parameters.spring_stiffness * (parameters.motor_speed_limit + np.abs(log.v[1:])) + 1.0
    clipped = log.ankle_saturated[1:] | log.ankle_saturated[:-1]
    assert np.all(rate[:, 1:] <= bound[:, 1:]) and np.all(rate[~clipped, 0] <= bound[~clipped, 0])
    assert clipped.sum() < 10


def test_ideal_actuators_and_sensing_leave_the_run_unchanged(tulip):
    robot = tulip
    controller = make_controller("vmc-hip-ankle", robot, gains="table-9-2")
    search, evaluator = _evaluator("vmc-hip-ankle", Effects())
    plain = Simulator(robot, SimulationConfig())
    push = GaussianPush.from_impulse(3.0)
    a = plain.run(controller, push, evaluator.q0, duration=0.5)
    b = evaluator.simulator.run(evaluator.controller, push, evaluator.q0, duration=0.5)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau_command, a.tau_applied)


def test_the_controller_sees_quantised_angles_and_the_measured_spring_torque(tulip):
    _, evaluator = _evaluator("qp", Effects(sea=True, sensing=True))
    recording = Recording(evaluator.controller)
    log = evaluator.simulator.run(recording, GaussianPush.from_impulse(2.0), evaluator.q0, duration=0.3)
    seen_q = np.array([q for q, _, _ in recording.seen])
    knee_and_hip = seen_q[:, 1:]
    np.testing.assert_allclose(np.round(knee_and_hip / COUNT) * COUNT, knee_and_hip, atol=1e-12)
    assert np.max(np.abs(knee_and_hip - log.q[:, 1:])) <= COUNT / 2 + 1e-12
    torques = np.array([torque for _, _, torque in recording.seen])
    resolution = evaluator.simulator.actuators.torque_resolution
    np.testing.assert_allclose(np.round(torques / resolution) * resolution, torques, atol=1e-9)


def test_the_rod_hit_is_what_the_robot_receives_and_matches_table_8_1(tulip):
    _, evaluator = _evaluator("vmc-hip-ankle", Effects.all())
    rod = DisturbanceRod(0.500, RodParameters())
    log = evaluator.simulator.run(evaluator.controller, rod, evaluator.q0, duration=rod.end_time + 0.01)
    assert float(np.sum(log.push_force) * 1e-3) == pytest.approx(rod.impulse, rel=1e-9)
    assert log.push_force[: int(0.09 / 1e-3)].max() == 0.0  # the hit starts at about contact_time = 0.1 s
    assert rod.impulse == pytest.approx(3.9, abs=0.1)  # Table 8-1, set 4, with the fitted cable length


@pytest.mark.parametrize("controller", ["vmc-hip-ankle", "qp"])
def test_experiment_grade_runs_repeat(controller):
    logs = []
    for _ in range(2):
        _, evaluator = _evaluator(controller, Effects.all())
        rod = DisturbanceRod(0.45, RodParameters())
        logs.append(evaluator.simulator.run(evaluator.controller, rod, evaluator.q0, duration=0.4))
    if controller.startswith("vmc"):  # the noise, the actuators and the rod repeat bit for bit
        np.testing.assert_array_equal(logs[0].q, logs[1].q)
        np.testing.assert_array_equal(logs[0].tau_command, logs[1].tau_command)
    else:  # fresh ProxQP solvers agree to ~1e-7 N m, not bit for bit (the same holds in the ideal simulation)
        np.testing.assert_allclose(logs[0].q, logs[1].q, atol=1e-8)
        np.testing.assert_allclose(logs[0].tau_command, logs[1].tau_command, atol=1e-5)


def test_a_different_sensing_seed_changes_the_run(tulip):
    runs = []
    for seed in (0, 1):
        search = SweepJob(model="tulip", controller="vmc-ankle", config=Effects(sensing=True).config(seed=seed))
        evaluator = Evaluator(search)
        runs.append(
            evaluator.simulator.run(evaluator.controller, GaussianPush.from_impulse(1.0), evaluator.q0, duration=0.3)
        )
    assert np.max(np.abs(runs[0].q - runs[1].q)) > 1e-5


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"actuator": "motor"}, "actuator must be one of"),
        ({"sensing": "perfect"}, "sensing must be one of"),
        ({"sensing_seed": -1}, "sensing_seed"),
        ({"sensing_seed": 1.5}, "sensing_seed"),
    ],
)
def test_bad_experiment_settings_are_named(options, message):
    with pytest.raises(ValueError, match=message):
        SimulationConfig(**options)


def test_a_rod_search_beyond_the_cables_reach_is_refused():
    with pytest.raises(ValueError, match="beyond what the rod"):
        SweepJob(model="tulip", controller="vmc-ankle", disturbance="rod", maximum=50.0)
    with pytest.raises(ValueError, match="disturbance must be one of"):
        SweepJob(model="tulip", controller="vmc-ankle", disturbance="hammer")


def test_the_experiment_lists_each_search_once_and_prints_three_tables():
    rows = experiment_jobs("tulip", ("pinocchio", "mujoco"))
    searches = {search for _, _, search in rows}
    # vmc-hip-ankle with every effect in Pinocchio belongs to tables 1 and 3, and qp with its derived
    # settings to tables 3 and 4: one search each
    assert len(rows) == 2 + 10 + 10 + 3 and len(searches) == len(rows) - 2
    assert {search.controller for table, _, search in rows if table == "qp"} >= {"mpc", "mpc-ankle"}
    fake = []
    for table, effects, search in rows:
        fake.append(
            {
                "table": table,
                "effects": effects.names,
                "label": effects.label,
                "controller": search.controller,
                "engine": search.config.engine,
                "max_impulse_Ns": 4.0,
                "rod_distance_m": 0.5 if effects.rod else None,
                "fall_reason": "x",
                "thesis_Ns": {"vmc-ankle": 3.9, "vmc-hip-ankle": 4.6}.get(search.controller),
                "checks": {},
                "options": dict(search.controller_options),
            }
        )
    text = format_tables(fake)
    assert text.count("Table ") >= 4 and "| ideal |" in text and "| sea |" in text and "mujoco" in text
    # --tables qp: only the QP table's searches, and only its table printed
    only_qp = experiment_jobs("tulip", ("pinocchio",), tables=("qp",))
    assert {table for table, _, _ in only_qp} == {"qp"} and len(only_qp) == 5
    text = format_tables([row for row in fake if row["table"] == "qp"])
    assert "Table 3" in text and "Table 1" not in text and "Table 4" not in text


def test_the_hardware_settings_stand_on_mujocos_soft_floor():
    """Issue 21's mechanism: the hardware settings' 10 Hz Kalman filter, whose process model holds the
    foot still, read MuJoCo's foot rocking as a leg motion and tipped the foot at 0.24 s after a 1 N s
    push (torque sources, true states; examples/qp_velocity_filter.py). Filtering the leg's angle to
    the ground, the same QP stands with the foot within a few mrad."""
    pytest.importorskip("mujoco")
    from tulip_qp.model import load_robot
    from tulip_qp.posture import equilibrium_posture
    from tulip_qp.qp.hardware_settings import DeclaredHardware

    robot = load_robot("tulip")
    simulator = Simulator(robot, SimulationConfig(contact="foot", engine="mujoco"))
    controller = make_controller("qp", robot, hardware=DeclaredHardware("sea", "thesis"))
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(1.0), q0, duration=1.0)
    assert not log.meta["outcome"]["fell"]
    assert np.abs(np.asarray(log.foot_q)[:, 2]).max() < 0.01


def test_the_hardware_settings_do_not_rock_heel_to_toe_on_mujocos_floor():
    """Issue 21's second mechanism: with the series-elastic actuators, TULip's sensing and MuJoCo's
    soft floor together (no two of them), a 1 N s push left the hardware settings' QP in a 3.2 Hz
    heel-to-toe limit cycle: the ankle torque between -8.5 and 24 N m, standard deviation 13 N m, the
    foot rocking by 25 mrad. The torque-rate rows of the declared actuator (the experiment's job)
    plan only torques the springs can reach, and the robot comes to rest."""
    pytest.importorskip("mujoco")
    search = job("tulip", "qp", Effects(foot=True, sea=True, sensing=True), "mujoco")
    evaluator = Evaluator(search)
    assert evaluator.controller.gains.torque_rate == (150.0, 1.67, 0.01)  # derived from the declared SEA
    log = evaluator.simulator.run(evaluator.controller, GaussianPush.from_impulse(1.0), evaluator.q0, duration=3.0)
    late = log.t >= 1.5
    assert not log.meta["outcome"]["fell"]
    assert np.std(np.asarray(log.tau_command)[late, 0]) < 5.0
    assert np.ptp(np.asarray(log.foot_q)[late, 2]) < 0.005
