"""What tipped the QP's foot on MuJoCo's floor: its velocity filter, measured one setting at a time.

``tulip-qp experiment --tables qp`` runs ``qp`` with the settings it derives for TULip's actuators and
sensing (:mod:`tulip_qp.qp.hardware_settings`; the "hardware settings" here, without the torque-rate
rows, which torque sources do not need): ICP gain 9.8 (10 when this was measured), no push observer,
and joint velocities from the Kalman filter of ``tulip_qp/qp/estimator.py``
(process noise 1 rad/s^2 on the QP's own planned accelerations, which hold the foot still). This
runs tulip ``qp`` on the free foot with *no other effect* (torque sources, the true joint state, a
Gaussian push of ``--impulse``) in both engines, with the default settings, the hardware settings,
and the hardware settings with one thing changed: true velocities instead of the filter, the
observer on, ICP gain 20, process noise 10 and 100 rad/s^2. It prints whether each run recovered
and the largest foot pitch, and each process noise's filter bandwidth: the natural frequency of the
steady-state filter's poles, eigenvalues of ``(I - K H) F`` for the estimator's own gains ``K``.
Before the filter ran on the leg's angle to the ground (``JointVelocityEstimator.update_on_foot``)
the hardware settings tipped the foot here; docs/experiment.md has the table before and after.
``--searches`` also runs the experiment's largest-push searches of ``qp`` (every effect on, both
engines; ``tulip_qp.experiment.job``) with the hardware settings' process noise at each of
``--noises`` (about 5 minutes per search on one core)::

    python examples/qp_velocity_filter.py [--impulse 1.0] [--searches] [--noises 1 10] [--json PATH]
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.sensing import ENCODER_COUNTS
from tulip_qp.model import load_robot
from tulip_qp.push import GaussianPush
from tulip_qp.qp.estimator import kalman_gains
from tulip_qp.qp.hardware_settings import DeclaredHardware, derived_options
from tulip_qp.simulation import simulate
from tulip_qp.study import parse_study, study_parser, write_json
from tulip_qp.sweep import run_sweep

HARDWARE = derived_options(load_robot("tulip"), DeclaredHardware("sea", "thesis"))
HARDWARE.pop("torque_rate")
VARIANTS = {
    "default settings": {},
    "hardware settings": dict(HARDWARE),
    "hardware, true velocities": {k: v for k, v in HARDWARE.items() if k != "acceleration_noise"},
    "hardware, observer on": {**HARDWARE, "observe_push": True},
    "hardware, ICP gain 20": {**HARDWARE, "icp_gain": 20.0},
    "hardware, process noise 10": {**HARDWARE, "acceleration_noise": 10.0},
    "hardware, process noise 100": {**HARDWARE, "acceleration_noise": 100.0},
}


def filter_bandwidth(process_noise: float, dt: float = 1e-3) -> float:
    """The steady-state filter's natural frequency (Hz): its poles' ``|ln z| / dt``."""
    gains = kalman_gains(dt, 2.0 * math.pi / ENCODER_COUNTS / math.sqrt(12.0), process_noise)
    transition = np.array([[1.0, dt], [0.0, 1.0]])
    closed = (np.eye(2) - np.outer(gains, [1.0, 0.0])) @ transition
    return float(np.abs(np.log(np.linalg.eigvals(closed.astype(complex)))).max() / dt / (2.0 * math.pi))


def searches(noises: list[float]) -> list[dict]:
    """The experiment's ``qp`` searches, every effect on, both engines, at each process noise."""
    keys, jobs = [], []
    for engine in ("mujoco", "pinocchio"):
        for noise in noises:
            base = job("tulip", "qp", Effects.all(), engine)
            options = tuple(sorted({**HARDWARE, "acceleration_noise": noise}.items()))
            keys.append((engine, noise))
            jobs.append(replace(base, controller_options=options))
    rows = []
    for (engine, noise), result in zip(keys, run_sweep(jobs, show_progress=False), strict=True):
        checks = result.checks
        rows.append(
            {
                "engine": engine,
                "process_noise": noise,
                "max_impulse_Ns": result.max_impulse_Ns,
                "tipped_recovered_runs": checks.get("tipped_recovered_runs", 0),
                "fall_reason": result.fall_reason,
            }
        )
        print(
            f"every effect, {engine:<9} process noise {noise:g}: {result.max_impulse_Ns:.2f} N s, "
            f"{rows[-1]['tipped_recovered_runs']} tipped recovered runs; first fall: {result.fall_reason}",
            flush=True,
        )
    return rows


def check(args) -> None:
    """The push and the process noises, before any run."""
    GaussianPush.from_impulse(args.impulse)
    for noise in args.noises:
        if not (math.isfinite(noise) and 0.0 < noise <= 1e4):
            raise ValueError(f"--noises must be in (0, 1e4] rad/s^2, got {noise}")


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--impulse", type=float, default=1.0, help="the Gaussian push (N s)")
    parser.add_argument("--searches", action="store_true", help="also the experiment-grade searches")
    parser.add_argument("--noises", nargs="+", type=float, default=[1.0, 10.0], help="process noises (rad/s^2)")
    args = parse_study(parser, check)
    robot = load_robot("tulip")
    rows = []
    for engine in ("mujoco", "pinocchio"):
        for name, options in VARIANTS.items():
            controller = make_controller("qp", robot, **options)
            log = simulate(
                robot, controller, GaussianPush.from_impulse(args.impulse), Effects(foot=True).config(engine)
            )
            row = {
                "engine": engine,
                "settings": name,
                "recovered": bool(log.outcome.recovered),
                "max_foot_pitch_rad": float(np.abs(log.foot_q[:, 2]).max()),
                "reason": log.outcome.reason,
            }
            rows.append(row)
            print(
                f"{engine:<9} {name:<28} {'recovered' if row['recovered'] else 'fell':<9} "
                f"foot pitch {1e3 * row['max_foot_pitch_rad']:6.1f} mrad  {row['reason']}",
                flush=True,
            )
    for noise in (1.0, 10.0, 100.0):
        print(f"process noise {noise:g} rad/s^2: filter bandwidth {filter_bandwidth(noise):.0f} Hz")
    if args.searches:
        rows += searches(args.noises)
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
