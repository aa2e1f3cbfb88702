"""Impulse of the disturbance rod against its release distance (thesis Fig. 8-2(b), Table 8-1).

Theory (eq 8-6, the rod stops dead) for the default cable length (fitted so that hits on the
simulated TULip deliver Table 8-1's impulses, ``examples/fit_rod_cable.py``), Table 8-1's
medians, and the simulated impulse of the rod model (:mod:`tulip_qp.hardware.rod`, 1 ms control steps)
hitting (a) an immovable target, (b) a free 5 kg mass, and (c) the robot, from
``results/rod_cable_fit.json`` where that file exists.

Run: ``python examples/rod_impulse.py [--out DIR] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from tulip_qp.hardware.rod import DisturbanceRod, RodParameters, theoretical_impulse
from tulip_qp.thesis import TABLE_8_1, TABLE_8_1_ANKLE

DT = 1e-3  # s, the simulator's control step
FREE_MASS = 5.0  # kg


def simulate(distance: float, mass: float | None) -> dict:
    """One hit against an immovable target (``mass`` None) or a free mass (kg) at rest; impulse and contact data."""
    rod = DisturbanceRod(distance)
    rod.reset(0.0)
    x = v = 0.0
    contact, v_before, v_after = [], None, None
    for k in range(int(math.ceil(rod.end_time / DT))):
        t, rod_velocity = k * DT, rod.velocity
        force = rod.update(t, x, v, DT)
        if force > 0.0:
            contact.append(t)
            v_before = rod_velocity if v_before is None else v_before
        elif contact and v_after is None:
            v_after = rod_velocity
        if mass is not None:  # exact for the force held over the step
            x += v * DT + 0.5 * force / mass * DT**2
            v += force / mass * DT
    target_after = 0.0 if mass is None else v
    return {
        "impulse": rod.impulse,
        "contact_start": contact[0],
        "contact_duration": len(contact) * DT,
        "restitution": (target_after - v_after) / v_before,
        "rod_velocity_after": v_after,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="figures", help="directory of rod_impulse.png")
    parser.add_argument("--json", default="results/rod_impulse.json", help="where to write the numbers")
    args = parser.parse_args()
    parameters = RodParameters()
    print(f"cable length (fitted on the robot, examples/fit_rod_cable.py): {parameters.cable_length:.4f} m")
    print(
        f"contact: k = {parameters.contact_stiffness:g} N/m, c = {parameters.contact_damping:g} N s/m, "
        f"m_r = {parameters.mass:g} kg"
    )
    rows = []
    for distance, measured in TABLE_8_1.items():
        immovable, free = simulate(distance, None), simulate(distance, FREE_MASS)
        rows.append(
            {
                "distance": distance,
                "table_8_1": measured,
                "table_8_1_ankle": TABLE_8_1_ANKLE.get(distance),
                "theory": theoretical_impulse(distance, parameters),
                "immovable": immovable,
                "free_mass": free,
            }
        )
    print(
        "| d_2 [m] | Table 8-1 [N s] | eq 8-6 [N s] | immovable [N s] | free 5 kg [N s] | contact 5 kg [s] | e 5 kg |"
    )
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        free = row["free_mass"]
        print(
            f"| {row['distance']:.3f} | {row['table_8_1']:.1f} | {row['theory']:.3f} | "
            f"{row['immovable']['impulse']:.3f} | {free['impulse']:.3f} | {free['contact_duration']:.3f} | "
            f"{free['restitution']:.3f} |"
        )
    first = rows[0]["immovable"]
    print(
        f"immovable target: contact {first['contact_duration']:.3f} s from t = {first['contact_start']:.3f} s, "
        f"restitution {first['restitution']:.3f}"
    )

    distances = np.linspace(0.3, 0.7, 81)
    figure = Figure(figsize=(6.4, 4.2))
    axes = figure.subplots()
    axes.plot(distances, [theoretical_impulse(d, parameters) for d in distances], "k-", label="eq 8-6 (rod stops dead)")
    axes.plot(list(TABLE_8_1), list(TABLE_8_1.values()), "ko", label="Table 8-1, hip-ankle")
    axes.plot(list(TABLE_8_1_ANKLE), list(TABLE_8_1_ANKLE.values()), "kx", label="Table 8-1, ankle")
    simulated = [row["distance"] for row in rows]
    axes.plot(simulated, [row["immovable"]["impulse"] for row in rows], "s--", label="model, immovable target")
    axes.plot(simulated, [row["free_mass"]["impulse"] for row in rows], "^--", label=f"model, free {FREE_MASS:g} kg")
    robot_fit = Path("results/rod_cable_fit.json")
    if robot_fit.exists():
        hits = json.loads(robot_fit.read_text())["rows"]
        axes.plot([h["d2_m"] for h in hits], [h["simulated_Ns"] for h in hits], "D-", label="model, simulated TULip")
    axes.set_xlabel("release distance $d_2$ [m]")
    axes.set_ylabel("impulse $I_d$ [N s]")
    axes.set_title(f"disturbance rod, $l$ = {parameters.cable_length:.3f} m, $m_r$ = {parameters.mass:g} kg")
    axes.grid(True, alpha=0.3)
    axes.legend()
    figure.tight_layout()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figure.savefig(out / "rod_impulse.png", dpi=150)
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"parameters": asdict(parameters), "free_mass": FREE_MASS, "rows": rows}, indent=2))
    print(f"wrote {out / 'rod_impulse.png'} and {path}")


if __name__ == "__main__":
    main()
