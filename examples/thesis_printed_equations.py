"""Which of the thesis's printed typos do its Table 7-3 numbers depend on?

The thesis simulated the DIPM in Matlab with the equations of motion of
Appendix B. As printed they contain three errors (see the README): the push
term of B-7d (wrong lever about the ankle), B-7b (second row lacks l_2 m_2)
and B-7c (wrong sign of g l_1 m_2 sin(phi_a)). This script integrates those
closed-form equations (RK4, 1 kHz, the thesis's CoP clip with F_z = m g and
24 N m) with the package's VMC controllers, with and without each typo, and
finds each largest allowable impulse. It is the only place in the package
where dynamics are hand-written: on purpose, to test the printed page.

The corrected closed forms equal Pinocchio (``tests/test_closed_forms.py``).

Run: ``python examples/thesis_printed_equations.py`` (about a minute).
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pinocchio as pin

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.thesis import THESIS_TABLE_7_3

VARIANTS = {
    "corrected equations": "",
    "printed push B-7d": "Q",
    "printed B-7d + B-7b": "QC",
    "printed B-7d + B-7b + B-7c": "QCG",
}


def dipm_parameters(robot):
    """l_1, c_1, c_2, m_1, m_2, I_1, I_2 of the DIPM, read from the URDF."""
    model = robot.model
    legs, trunk = model.inertias[1], model.inertias[2]
    return (
        model.jointPlacements[2].translation[2],
        legs.lever[2],
        trunk.lever[2],
        legs.mass,
        trunk.mass,
        legs.inertia[1, 1],
        trunk.inertia[1, 1],
    )


def acceleration(q, v, tau, push, parameters, typos, g):
    """Appendix B, eq. (B-6), with the chosen typos (c_i in place of l_i / 2)."""
    l1, c1, c2, m1, m2, i1, i2 = parameters
    a, h = q
    da, dh = v
    mass = np.array(
        [
            [
                m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * math.cos(h)) + i1 + i2,
                m2 * (c2**2 + l1 * c2 * math.cos(h)) + i2,
            ],
            [m2 * (c2**2 + l1 * c2 * math.cos(h)) + i2, m2 * c2**2 + i2],
        ]
    )
    second = 0.5 * l1 * da**2 * math.sin(h) if "C" in typos else m2 * l1 * c2 * da**2 * math.sin(h)
    coriolis = np.array([-m2 * l1 * c2 * math.sin(h) * (dh**2 + 2 * da * dh), second])
    sign = 1.0 if "G" in typos else -1.0
    gravity = np.array(
        [
            -g * c2 * m2 * math.sin(a + h) - g * c1 * m1 * math.sin(a) + sign * g * l1 * m2 * math.sin(a),
            -g * c2 * m2 * math.sin(a + h),
        ]
    )
    ankle_lever = l1 * math.cos(a) if "Q" in typos else l1 * math.cos(a) + c2 * math.cos(a + h)
    generalised = tau - push * np.array([ankle_lever, c2 * math.cos(a + h)])
    return np.linalg.solve(mass, generalised - coriolis - gravity)


def recovered(model_name: str, controller_name: str, impulse: float, typos: str) -> bool:
    """One push with the package's outcome criterion (joint range, CoM in the foot, ICP back within 2 cm)."""
    robot = load_robot(model_name)
    data = robot.data()
    controller = make_controller(controller_name, robot)
    parameters = dipm_parameters(robot)
    g, weight, dt = robot.gravity, robot.mass_above_ankle * robot.gravity, 1e-3
    q, v = equilibrium_posture(robot, controller), np.zeros(2)
    controller.reset()
    push = GaussianPush.from_impulse(impulse)
    for k in range(int(round((push.end_time + 3.0) / dt)) + 1):
        t = k * dt
        tau = np.clip(controller(q, v), -robot.effort_limit, robot.effort_limit)
        tau[robot.ankle] = np.clip(tau[robot.ankle], weight * robot.heel_x, weight * robot.toe_x)  # eq. (7-2)

        def f(qs, vs, ts, tau=tau):
            return vs, acceleration(qs, vs, tau, push.force(ts), parameters, typos, g)

        k1 = f(q, v, t)
        k2 = f(q + dt / 2 * k1[0], v + dt / 2 * k1[1], t + dt / 2)
        k3 = f(q + dt / 2 * k2[0], v + dt / 2 * k2[1], t + dt / 2)
        k4 = f(q + dt * k3[0], v + dt * k3[1], t + dt)
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if np.any(q < robot.lower) or np.any(q > robot.upper):
            return False
        com_x = pin.centerOfMass(robot.model, data, q)[0]
        if not robot.heel_x <= com_x <= robot.toe_x:
            return False
    return abs(controller.status.icp - controller.icp_desired) <= 0.02


def largest(args: tuple[str, str]) -> float:
    controller_name, typos = args
    low, high = 0.0, None
    for impulse in np.arange(1.0, 25.0, 1.0):
        if recovered("dipm", controller_name, impulse, typos):
            low = impulse
        else:
            high = impulse
            break
    if high is None:
        return low
    while high - low > 0.01:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if recovered("dipm", controller_name, middle, typos) else (low, middle)
    return low


def main() -> None:
    cases = [(controller, typos) for typos in VARIANTS.values() for controller in ("vmc-ankle", "vmc-hip-ankle")]
    with ProcessPoolExecutor() as pool:
        limits = list(pool.map(largest, cases))
    print("| DIPM equations (CoP clip with m g) | vmc-ankle [N s] | vmc-hip-ankle [N s] |")
    print("|---|---|---|")
    for index, name in enumerate(VARIANTS):
        print(f"| {name} | {limits[2 * index]:.2f} | {limits[2 * index + 1]:.2f} |")
    print(f"| thesis Table 7-3 | {THESIS_TABLE_7_3['vmc-ankle']:.2f} | {THESIS_TABLE_7_3['vmc-hip-ankle']:.2f} |")


if __name__ == "__main__":
    main()
