"""Thesis chapter 5 / Appendix A: analytic regions against the nonlinear IPM/IPFM, push limits, CLI."""

import json
import math
import xml.etree.ElementTree as ET
from dataclasses import asdict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.push import DEFAULT_SIGMA, GaussianPush
from tulip_qp.simple_models import (
    SimpleModelParams,
    lipfm_band,
    lipfm_margin,
    lipm_band,
    locked_joint_impulse,
    simulate,
    simulate_batch,
)

THESIS = SimpleModelParams.thesis()


def _states_with_icp(params, icp, velocities):
    """Initial CoM states (x, xdot) whose LIPM ICP is ``icp`` (m), one per velocity (m/s)."""
    velocities = np.asarray(velocities, dtype=float)
    return icp - velocities / params.omega, velocities


def test_thesis_parameters_and_closed_forms():
    p = THESIS
    assert lipm_band(p) == (-0.048, 0.138)
    margin, t_max = lipfm_margin(p)
    # eq. 5-17 and 5-16 recomputed by hand from Table 5-3
    assert t_max == pytest.approx(math.sqrt(0.680 * 1.05 / 24.0), rel=1e-12)
    omega = math.sqrt(9.81 / 0.7)
    assert margin == pytest.approx(24.0 / (17.94 * 9.81) * (1 - math.exp(-omega * t_max)) ** 2, rel=1e-12)
    assert lipfm_band(p) == pytest.approx((-0.048 - margin, 0.138 + margin))


def test_locked_joint_impulse_matches_appendix_a():
    value = locked_joint_impulse(THESIS)
    assert value == pytest.approx(6.23, rel=0.01)
    # b = 0.093 m, h1 = 0.7 m: the energy to lift the CoM onto the toe equals the kinetic energy of the push
    h_d = math.hypot(0.093, 0.7) - 0.7
    assert 0.5 * value**2 / 17.94 == pytest.approx(17.94 * 9.81 * h_d, rel=1e-12)


@pytest.mark.parametrize("model, band", [("ipm", lipm_band), ("ipfm", lipfm_band)])
def test_nonlinear_regions_follow_the_linear_bands(model, band):
    """Inside the band by 5 mm: recovered; outside by 10 mm: falls (velocities -0.5..0.5 m/s)."""
    low, high = band(THESIS)
    velocities = np.linspace(-0.5, 0.5, 11)
    inside = [_states_with_icp(THESIS, icp, velocities) for icp in (low + 0.005, 0.5 * (low + high), high - 0.005)]
    outside = [_states_with_icp(THESIS, icp, velocities) for icp in (low - 0.010, high + 0.010, high + 0.05)]
    x_in = np.concatenate([s[0] for s in inside])
    v_in = np.concatenate([s[1] for s in inside])
    x_out = np.concatenate([s[0] for s in outside])
    v_out = np.concatenate([s[1] for s in outside])
    result_in = simulate_batch(THESIS, model, x_in, v_in)
    result_out = simulate_batch(THESIS, model, x_out, v_out)
    assert np.all(result_in["recovered"])
    assert np.all(result_out["fell"]) and not np.any(result_out["recovered"])


def test_flywheel_extends_the_region_beyond_the_ankle_strategy():
    """ICP between l_f and l_f + P: the IPM falls, the IPFM recovers."""
    margin, _ = lipfm_margin(THESIS)
    x0, v0 = _states_with_icp(THESIS, THESIS.toe_x + 0.5 * margin, np.linspace(-0.4, 0.4, 5))
    assert np.all(simulate_batch(THESIS, "ipm", x0, v0)["fell"])
    assert np.all(simulate_batch(THESIS, "ipfm", x0, v0)["recovered"])


def test_ipfm_inside_the_foot_never_uses_the_flywheel():
    # settled within 1 s (the horizon here, 1.5 s, judges recovery at its end)
    run = simulate(THESIS, "ipfm", com_x0=0.1, com_velocity0=0.0, settle_time=1.5)
    ipm = simulate(THESIS, "ipm", com_x0=0.1, com_velocity0=0.0, settle_time=1.5)
    assert run.recovered and np.all(run.flywheel_torque == 0.0)
    np.testing.assert_allclose(run.com_x, ipm.com_x, atol=1e-14)


def test_bang_bang_profile_is_symmetric_and_stops_at_theta_max():
    """A push needing the whole budget: +tau for n steps, -tau for n steps, then 0; |phi| <= theta_max."""
    run = simulate(THESIS, "ipfm", push=GaussianPush.from_impulse(8.5))
    torque = run.flywheel_torque
    active = np.flatnonzero(torque != 0.0)
    first, last = active[0], active[-1]
    segment = torque[first : last + 1]
    n = segment.size // 2
    _, t_max = lipfm_margin(THESIS)
    assert n == math.floor(t_max / 1e-3 + 1e-9)  # the full T_max in whole 1 ms steps
    assert np.all(segment[:n] == -THESIS.tau_max) and np.all(segment[n:] == THESIS.tau_max)
    assert np.all(torque[last + 1 :] == 0.0)
    assert np.max(np.abs(run.flywheel_angle)) <= THESIS.theta_max
    # independent recomputation: constant torque from rest, n steps each way, ends at rest at tau (n h)^2 / I
    assert abs(run.flywheel_angle[-1]) == pytest.approx(THESIS.tau_max * (n * 1e-3) ** 2 / THESIS.flywheel_inertia)
    assert run.flywheel_velocity[-1] == pytest.approx(0.0, abs=1e-12)


# Each example is a batch of 5-12 runs, simulated at once (a batch of ten costs about 1.5 single runs):
# six examples search 30-72 pushes and initial states, more than the fifteen single runs this replaces.
@settings(max_examples=6, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-14.0, 14.0), st.floats(-0.15, 0.25), st.floats(-0.6, 0.6)), min_size=5, max_size=12)
)
def test_flywheel_never_exceeds_theta_max(runs):
    impulse, x0, v0 = (np.array(values) for values in zip(*runs, strict=True))
    result = simulate_batch(THESIS, "ipfm", x0, v0, impulse, settle_time=1.0)
    assert np.all(result["max_flywheel_angle"] <= THESIS.theta_max + 1e-12)


def test_largest_impulse_brackets_the_outcome(cli_results):
    """The returned impulse is recovered and 0.01 N s more is not (scan + bisection).

    The limit is the command's (``cli_results``): ``largest_impulse_ipm`` of the thesis's parameters at
    the default sigma, searched once for the module.
    """
    assert cli_results["params"] == asdict(THESIS) and cli_results["sigma_s"] == DEFAULT_SIGMA
    limit = cli_results["ipm_Ns"]
    outcome = simulate_batch(THESIS, "ipm", THESIS.icp_desired, 0.0, [limit, limit + 0.01])["recovered"]
    assert outcome.tolist() == [True, False]


def test_from_robot_reads_the_urdf(tulip):
    params = SimpleModelParams.from_robot(tulip)
    root = ET.parse(tulip.path).getroot()
    trunk = root.find("link[@name='trunk']/inertial")
    mass = float(trunk.find("mass").get("value"))
    offset = np.array([float(v) for v in trunk.find("origin").get("xyz").split()])
    iyy = float(trunk.find("inertia").get("iyy"))
    assert params.flywheel_inertia == pytest.approx(iyy + mass * (offset[0] ** 2 + offset[2] ** 2), rel=1e-12)
    hip = root.find("joint[@name='hip_pitch']/limit")
    assert params.tau_max == float(hip.get("effort"))
    assert params.theta_max == pytest.approx(min(abs(float(hip.get("lower"))), float(hip.get("upper"))))
    # the simple models carry every body above the foot (the foot stands on the ground)
    link_masses = [
        float(link.find("inertial/mass").get("value"))
        for link in root.iter("link")
        if link.get("name") != "foot" and link.find("inertial/mass") is not None
    ]
    assert params.mass == pytest.approx(sum(link_masses))
    assert (params.heel_x, params.toe_x) == (tulip.heel_x, tulip.toe_x)
    # straight chain tilted by the ankle angle a: CoM at (d sin, d cos) with x = icp_desired
    assert params.com_height**2 + params.icp_desired**2 == pytest.approx(_straight_chain_com_distance(root) ** 2)


def _straight_chain_com_distance(root) -> float:
    """Distance ankle -> CoM of a straight chain, from the URDF's joint and inertial origins."""
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    total, moment = 0.0, 0.0
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None or link.get("name") == "foot":  # the foot stands on the ground
            continue
        height, name = float(inertial.find("origin").get("xyz").split()[2]), link.get("name")
        while name in joints and joints[name].get("type") != "fixed":
            height += float(joints[name].find("origin").get("xyz").split()[2])
            name = joints[name].find("parent").get("link")
        mass = float(inertial.find("mass").get("value"))
        total, moment = total + mass, moment + mass * height
    return moment / total


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``tulip-qp simple-models --json --out``, once for the module: its results and its figures' folder.

    The command searches both limits (Table 5-5) and draws the figures with them, as a user's run does:
    the figure test reads that folder instead of drawing its own set.
    """
    from tulip_qp.cli import main

    root = tmp_path_factory.mktemp("simple")
    assert main(["simple-models", "--json", str(root / "table.json"), "--out", str(root / "figures")]) == 0
    return json.loads((root / "table.json").read_text()), root / "figures"


@pytest.fixture(scope="module")
def cli_results(cli_run):
    return cli_run[0]


def test_cli_json_keys(cli_results):
    for key in (
        "locked_joint_Ns",
        "ipm_Ns",
        "ipfm_Ns",
        "lipfm_P_m",
        "T_max_s",
        "sigma_s",
        "thesis_ipm_Ns",
        "thesis_ipfm_Ns",
        "thesis_locked_joint_Ns",
    ):
        assert key in cli_results
    assert cli_results["sigma_s"] == DEFAULT_SIGMA
    assert cli_results["lipfm_P_m"] == pytest.approx(lipfm_margin(THESIS)[0])


def test_push_limits_match_table_5_5(cli_results):
    """Default sigma 0.08/6 s (the thesis's ~0.08 s pushes): within 3 % of 6.58 and 8.79 N s."""
    assert cli_results["ipm_Ns"] == pytest.approx(6.58, rel=0.03)
    assert cli_results["ipfm_Ns"] == pytest.approx(8.79, rel=0.03)
    assert cli_results["locked_joint_Ns"] == pytest.approx(6.23, rel=0.01)


def test_cli_help(capsys):
    from tulip_qp.cli import build_parser

    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args(["simple-models", "--help"])
    assert exit_info.value.code == 0
    assert "--sigma" in capsys.readouterr().out


def test_figures_are_written(cli_run):
    """The command's ``--out``: figures 5-2, 5-8, 5-9 and the push responses 5-5/5-11, each as PNG and PDF."""
    paths = sorted(cli_run[1].iterdir())
    names = {path.name for path in paths}
    for stem in ("fig5-2_lipm_band", "fig5-8_lipfm_band", "fig5-9_phase_portraits", "fig5-5_5-11_push_responses"):
        assert {f"{stem}.png", f"{stem}.pdf"} <= names
    assert len(paths) == 8 and all(path.stat().st_size > 1000 for path in paths)
    for path in paths:
        head = path.read_bytes()[:8]
        assert head.startswith(b"\x89PNG" if path.suffix == ".png" else b"%PDF")
