"""The disturbance rod of thesis chapter 8 (tulip_qp.hardware.rod): swing, contact, impulse, fit."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tulip_qp.hardware.fitting import fit_cable_length
from tulip_qp.hardware.rod import (
    DEFAULT_CABLE_LENGTH,
    DisturbanceRod,
    G,
    RodParameters,
    distance_for_impulse,
    impact_velocity,
    release_height,
    theoretical_impulse,
)
from tulip_qp.thesis import TABLE_8_1

DT = 1e-3
DISTANCES = (0.3, 0.425, 0.6, 1.0)


def hit(rod, mass=None, point_x=0.0, dt=DT):
    """Run the rod against a target at ``point_x``: immovable (mass None) or a free mass (kg) at rest.

    Returns per step: time, force, rod velocity and target velocity at the step's start.
    """
    rod.reset(point_x)
    x, v = point_x, 0.0
    rows = []
    for k in range(int(round((rod.end_time + 0.05) / dt))):
        t = k * dt
        rows.append((t, 0.0, rod.velocity, v))
        force = rod.update(t, x, v, dt)
        rows[-1] = (t, force, rows[-1][2], v)
        if mass is not None:  # exact for the force held over the step
            x += v * dt + 0.5 * force / mass * dt**2
            v += force / mass * dt
    return np.array(rows)


def contact_span(rows):
    """Indices of the first and one past the last step with a nonzero force."""
    touching = np.flatnonzero(rows[:, 1] != 0.0)
    return touching[0], touching[-1] + 1


@pytest.mark.parametrize("contact_time", (0.1, 0.55))  # 0.55 s: most of the swing from release
@pytest.mark.parametrize("distance", DISTANCES)
def test_free_swing_reaches_eq_8_4_at_the_bottom_at_contact_time(distance, contact_time):
    rod = DisturbanceRod(distance, RodParameters(contact_time=contact_time))
    rod.reset(0.0)
    dt = 1e-4
    speeds = []
    for k in range(int(round(2 * rod.parameters.contact_time / dt))):
        speeds.append(rod.velocity)
        rod.update(k * dt, 10.0, 0.0, dt)  # target far ahead: no contact
    assert rod.impulse == 0.0
    assert max(speeds) == pytest.approx(impact_velocity(distance, rod.parameters), rel=1e-4)
    assert int(np.argmax(speeds)) * dt == pytest.approx(rod.parameters.contact_time, abs=2e-4)


@pytest.mark.parametrize("distance", DISTANCES)
def test_initial_state_is_the_swing_from_release(distance):
    """Independent integration from release at rest (angle asin(d / l)) to contact_time before the bottom."""
    p = RodParameters()
    g_over_l = G / p.cable_length

    def swing(_, y):
        return [y[1], -g_over_l * math.sin(y[0])]

    def bottom(_, y):
        return y[0]

    bottom.terminal = True
    start = [-math.asin(distance / p.cable_length), 0.0]
    to_bottom = solve_ivp(swing, (0.0, 10.0), start, events=bottom, rtol=1e-12, atol=1e-12)
    quarter = to_bottom.t_events[0][0]
    before = solve_ivp(swing, (0.0, quarter - p.contact_time), start, rtol=1e-12, atol=1e-12).y[:, -1]
    rod = DisturbanceRod(distance, p)
    rod.reset(0.3)
    assert rod.velocity == pytest.approx(p.cable_length * math.cos(before[0]) * before[1], rel=1e-8)


def test_first_contact_begins_at_contact_time():
    rod = DisturbanceRod(0.5)
    rows = hit(rod, point_x=0.2)
    first, _ = contact_span(rows)
    assert rows[first, 0] == pytest.approx(rod.parameters.contact_time, abs=2e-3)


@pytest.mark.parametrize("distance", (0.425, 0.6))
def test_elastic_hit_on_an_immovable_target_doubles_the_momentum(distance):
    rod = DisturbanceRod(distance, RodParameters(contact_damping=0.0))
    rows = hit(rod)
    momentum = rod.parameters.mass * impact_velocity(distance, rod.parameters)
    assert rod.impulse == pytest.approx(2.0 * momentum, rel=0.01)
    first, after = contact_span(rows)
    # no energy lost or gained (the held force's half-step lag alone would add 2.5 % to the speed)
    assert rows[after, 2] == pytest.approx(-rows[first, 2], rel=1e-4)


@pytest.mark.parametrize("distance", (0.425, 0.6))
def test_damped_hit_on_an_immovable_target_obeys_the_momentum_theorem(distance):
    rod = DisturbanceRod(distance)
    rows = hit(rod)
    momentum = rod.parameters.mass * impact_velocity(distance, rod.parameters)
    assert momentum < rod.impulse < 2.0 * momentum
    first, after = contact_span(rows)
    v_before, v_after = rows[first, 2], rows[after, 2]
    assert v_after < 0.0  # it bounces back
    assert rod.impulse == pytest.approx(rod.parameters.mass * (v_before - v_after), rel=0.02)  # eq 8-5


@pytest.mark.parametrize("mass", (2.0, 5.0, 20.0))
def test_momentum_of_rod_and_free_mass_is_conserved_during_contact(mass):
    rod = DisturbanceRod(0.5)
    rows = hit(rod, mass=mass)
    first, after = contact_span(rows)
    total = rod.parameters.mass * rows[first : after + 1, 2] + mass * rows[first : after + 1, 3]
    assert total == pytest.approx(np.full_like(total, total[0]), rel=0.02)
    assert rod.impulse == pytest.approx(mass * rows[after, 3], rel=1e-12)  # all of it went into the mass


def test_defaults_stop_the_rod_on_a_5_kg_mass_within_the_thesis_contact_time():
    """The documented choice: restitution about m_r / M, contact about 0.07 s (thesis Fig. 9-1)."""
    rod = DisturbanceRod(0.5)
    rows = hit(rod, mass=5.0)
    first, after = contact_span(rows)
    v_before = rows[first, 2]
    assert abs(rows[after, 2]) < 0.02 * v_before
    assert (after - first) * DT == pytest.approx(0.07, abs=0.003)
    assert rod.impulse == pytest.approx(theoretical_impulse(0.5, rod.parameters), rel=0.03)


def test_force_is_zero_outside_the_single_hit_never_negative_and_held_over_the_step():
    rod = DisturbanceRod(0.5)
    assert rod.force(0.0) == 0.0
    rod.reset(0.0)
    forces = []
    for k in range(int(round(rod.end_time / DT)) + 100):
        t = k * DT
        ended = any(forces) and not any(forces[-20:])
        point_x = -0.5 if ended else 0.0  # after the hit the target moves into the rod's path
        forces.append(rod.update(t, point_x, 0.0, DT))
        for fraction in (0.0, 0.37, 0.999):
            assert rod.force(t + fraction * DT) == forces[-1]
    forces = np.array(forces)
    touching = np.flatnonzero(forces)
    assert np.all(forces >= 0.0)
    assert touching.size > 50 and np.all(np.diff(touching) == 1)  # one contiguous hit
    assert (touching[-1] + 1) * DT <= rod.end_time


def test_direction_mirrors_the_hit():
    forward, backward = DisturbanceRod(0.5, direction=1), DisturbanceRod(0.5, direction=-1)
    forward.reset(0.1)
    backward.reset(-0.1)
    for k in range(400):
        assert backward.update(k * DT, -0.1, 0.0, DT) == -forward.update(k * DT, 0.1, 0.0, DT)
    assert forward.impulse > 0.0 and backward.impulse == forward.impulse


def test_eq_8_2_to_8_6_by_hand():
    p = RodParameters(cable_length=1.0)
    assert release_height(0.6, p) == pytest.approx(0.2, abs=1e-12)
    assert release_height(0.8, p) == pytest.approx(0.4, abs=1e-12)
    assert impact_velocity(0.6, p) == pytest.approx(math.sqrt(2.0 * 9.81 * 0.2), rel=1e-12)
    assert theoretical_impulse(0.6, p) == pytest.approx(2.9 * math.sqrt(2.0 * 9.81 * 0.2), rel=1e-12)


@pytest.mark.parametrize("distance", (0.05, 0.425, 0.6, 1.3))
def test_distance_for_impulse_inverts_eq_8_6(distance):
    p = RodParameters()
    assert distance_for_impulse(theoretical_impulse(distance, p), p) == pytest.approx(distance, rel=1e-9)


@pytest.mark.parametrize("impulse", (0.0, -1.0, math.nan, 2.9 * math.sqrt(2.0 * 9.81 * DEFAULT_CABLE_LENGTH) * 1.001))
def test_distance_for_impulse_rejects_what_the_cable_does_not_allow(impulse):
    with pytest.raises(ValueError, match="impulse"):
        distance_for_impulse(impulse, RodParameters())


def test_fit_cable_length_recovers_a_known_length():
    known = 1.7
    table = {d: theoretical_impulse(d, RodParameters(cable_length=known)) for d in TABLE_8_1}
    theory = lambda length, d: theoretical_impulse(d, RodParameters(cable_length=length))  # noqa: E731
    assert fit_cable_length(theory, table) == pytest.approx(known, abs=1e-4)
    # eq. 8-6 alone fitted to Table 8-1 wants shorter cables than the robot fit (the rod does not stop dead)
    assert 1.38 < fit_cable_length(theory) < 1.45 < DEFAULT_CABLE_LENGTH
    assert RodParameters().cable_length == DEFAULT_CABLE_LENGTH


@pytest.mark.parametrize("distance", (0.0, -0.1, DEFAULT_CABLE_LENGTH, 2.0, math.nan))
def test_bad_distance_is_rejected(distance):
    with pytest.raises(ValueError, match=rf"distance.*{distance}"):
        DisturbanceRod(distance)


@pytest.mark.parametrize(
    ("name", "value"),
    [("contact_stiffness", -1.0), ("mass", math.nan), ("cable_length", 0.0), ("contact_damping", -1.0)],
)
def test_bad_parameters_are_rejected(name, value):
    with pytest.raises(ValueError, match=rf"{name}.*{value}"):
        RodParameters(**{name: value})


def test_contact_time_beyond_the_quarter_swing_and_misuse_are_rejected():
    with pytest.raises(ValueError, match="contact_time.*0.9"):
        DisturbanceRod(0.5, RodParameters(contact_time=0.9))
    rod = DisturbanceRod(0.5)
    with pytest.raises(RuntimeError, match="reset"):
        rod.update(0.0, 0.0, 0.0, DT)
    rod.reset(0.0)
    with pytest.raises(ValueError, match="clock"):
        rod.update(0.5, 0.0, 0.0, DT)


def test_deterministic_and_describable():
    first, second = hit(DisturbanceRod(0.475), mass=5.0), hit(DisturbanceRod(0.475), mass=5.0)
    assert first[:, 1].tobytes() == second[:, 1].tobytes()
    rod = DisturbanceRod(0.475)
    hit(rod, mass=5.0)
    summary = json.loads(json.dumps(rod.describe()))
    assert summary["distance"] == 0.475 and summary["impulse"] == rod.impulse
    assert summary["theoretical_impulse"] == theoretical_impulse(0.475, rod.parameters)
