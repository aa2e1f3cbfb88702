"""Fit TULip's series-elastic actuator model to the thesis's measured torque bandwidths.

Thesis section 2-2-2: 10-15 Hz for torques up to 5 N m, about 5-10 Hz between 5 and 12 N m,
read as one falling curve through (1 N m, 15 Hz), (5 N m, 10 Hz), (12 N m, 5 Hz). With k_s and
T_m fixed (assumptions, :mod:`tulip_qp.hardware.actuators`), f_tau, w_max and a_max are fitted by
least squares on log(bandwidth / target) at 1-12 N m: first at a 2 ms describing-function step,
then refined at 1 ms, and the result checked at 0.1 ms, as are the rounded defaults of
:class:`~tulip_qp.hardware.actuators.SeaParameters`. Also reports 10-90 % rise times of locked-joint
steps beside the thesis's ~0.1 s (section 10-1-2).

Run: ``python examples/sea_fit.py [--out DIR] [--json PATH]`` (writes DIR/sea_fit.png, the
JSON and, beside it, sea_fit.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.hardware.fitting import bandwidth, describing_function_magnitude, rise_time, step_response
from tulip_qp.thesis import THESIS_RISE_TIME

AMPLITUDES = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0)  # N m
TARGET_POINTS = ((1.0, 15.0), (5.0, 10.0), (12.0, 5.0))  # (N m, Hz)
STEPS = (1.0, 5.0, 10.0)  # N m
FITTED = ("torque_bandwidth", "motor_speed_limit", "motor_acceleration_limit")
INITIAL = (12.0, 1.5, 100.0)  # Hz, rad/s, rad/s^2
STAGES = ((2e-3, 60), (1e-3, 5))  # describing-function step (s), most residual evaluations
CHECK_DT = 1e-4  # s


def target(amplitude: float) -> float:
    """Thesis bandwidth (Hz) read as one piecewise-linear curve in the amplitude (N m)."""
    torques, frequencies = zip(*TARGET_POINTS, strict=True)
    return float(np.interp(amplitude, torques, frequencies))


def band(amplitude: float) -> tuple[float, float]:
    """The thesis's measured band (Hz) for an amplitude (N m); 5 N m belongs to the lower-torque band."""
    return (10.0, 15.0) if amplitude <= 5.0 else (5.0, 10.0)


def _bandwidth(parameters: SeaParameters, dt: float, amplitude: float) -> float:
    return bandwidth(parameters, amplitude, dt=dt)


def bandwidths(pool: ProcessPoolExecutor, parameters: SeaParameters, dt: float) -> np.ndarray:
    """Bandwidth (Hz) at every amplitude of :data:`AMPLITUDES`, one process per amplitude."""
    return np.array(list(pool.map(partial(_bandwidth, parameters, dt), AMPLITUDES)))


def with_values(values: np.ndarray) -> SeaParameters:
    return dataclasses.replace(SeaParameters(), **dict(zip(FITTED, map(float, values), strict=True)))


def fit(pool: ProcessPoolExecutor) -> tuple[SeaParameters, float]:
    """Least squares on log(bandwidth / target), coarse step then fine; returns the fit and its cost."""
    targets = np.array([target(a) for a in AMPLITUDES])
    x = np.array(INITIAL)
    for dt, evaluations in STAGES:
        result = least_squares(
            lambda v, dt=dt: np.log(bandwidths(pool, with_values(v), dt) / targets),
            x,
            x_scale=x,
            diff_step=1e-3,  # the bandwidths are solved to 1e-6 Hz and the model has kinks (clips)
            bounds=([1.0, 0.05, 1.0], [100.0, 50.0, 1e5]),
            xtol=1e-4,
            ftol=1e-6,
            max_nfev=evaluations,
        )
        x = result.x
        values = dict(zip(FITTED, np.round(x, 4).tolist(), strict=True))
        print(f"dt {dt * 1e3:.1f} ms: {values}, cost {result.cost:.5f}, {result.nfev} evaluations")
    return with_values(x), float(result.cost)


def _gains(parameters: SeaParameters, frequencies: np.ndarray, amplitude: float) -> list[float]:
    return [describing_function_magnitude(parameters, amplitude, f, dt=5e-4) for f in frequencies]


def write_figure(pool: ProcessPoolExecutor, parameters: SeaParameters, path: Path) -> None:
    """Step responses (left) and describing-function magnitudes against the thesis's bands (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for amplitude in STEPS:
        t, torque = step_response(parameters, amplitude)
        left.plot(1e3 * t, torque / amplitude, label=f"{amplitude:g} N m")
    left.axvline(1e3 * THESIS_RISE_TIME, color="grey", ls=":", label="thesis rise time ~0.1 s")
    left.set(xlabel="time [ms]", ylabel="spring torque / command", title="locked-joint step responses")
    left.legend()
    frequencies = np.geomspace(1.0, 40.0, 25)
    right.axvspan(10.0, 15.0, color="tab:blue", alpha=0.12, label="thesis: 10-15 Hz up to 5 N m")
    right.axvspan(5.0, 10.0, color="tab:red", alpha=0.12, label="thesis: 5-10 Hz at 5-12 N m")
    amplitudes = (1.0, 3.0, 5.0, 8.0, 12.0)
    for amplitude, gain in zip(amplitudes, pool.map(partial(_gains, parameters, frequencies), amplitudes), strict=True):
        right.semilogx(frequencies, 20.0 * np.log10(gain), label=f"{amplitude:g} N m")
    right.axhline(-20.0 * math.log10(math.sqrt(2.0)), color="k", ls="--", lw=0.8, label="-3 dB")
    right.set(xlabel="frequency [Hz]", ylabel="|fundamental| / amplitude [dB]", title="describing function")
    right.set_xlim(1.0, 40.0)
    right.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def markdown(report: dict) -> str:
    fitted, defaults = report["fitted"], report["defaults"]
    lines = [
        "# SEA model fitted to the thesis's torque bandwidths (section 2-2-2)",
        "",
        f"Assumed: k_s = {defaults['spring_stiffness']:g} N m/rad, T_m = {1e3 * defaults['motor_time_constant']:g} ms. "
        f"Fitted: f_tau = {fitted['torque_bandwidth']:.3f} Hz, w_max = {fitted['motor_speed_limit']:.4f} rad/s, "
        f"a_max = {fitted['motor_acceleration_limit']:.2f} rad/s^2 (cost {report['cost']:.5f}). "
        f"Defaults: f_tau = {defaults['torque_bandwidth']:g} Hz, w_max = {defaults['motor_speed_limit']:g} rad/s, "
        f"a_max = {defaults['motor_acceleration_limit']:g} rad/s^2. Bandwidths at a {1e3 * CHECK_DT:g} ms step.",
        "",
        "| amplitude [N m] | target [Hz] | thesis band [Hz] | fitted [Hz] | inside | defaults [Hz] | inside |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in report["bandwidth"]:
        low, high = row["band"]
        lines.append(
            f"| {row['amplitude']:g} | {row['target']:.2f} | {low:g}-{high:g} | {row['fitted']:.2f} | "
            f"{'yes' if row['fitted_inside'] else 'no'} | {row['defaults']:.2f} | "
            f"{'yes' if row['defaults_inside'] else 'no'} |"
        )
    lines += [
        "",
        "| step [N m] | rise time 10-90 %, fitted [s] | defaults [s] | thesis (ankle, section 10-1-2) [s] |",
        "|---|---|---|---|",
    ]
    for row in report["rise_time"]:
        lines.append(f"| {row['amplitude']:g} | {row['fitted']:.4f} | {row['defaults']:.4f} | ~{THESIS_RISE_TIME:g} |")
    lines += [
        "",
        "Locked-joint steps. The thesis's ~0.1 s is longer than a first-order loop of 10-15 Hz rises "
        "(0.35 / f = 23-35 ms); the model does not reproduce it.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="figures", help="folder of the figure (default: figures/)")
    parser.add_argument("--json", default="results/sea_fit.json", help="JSON report; sea_fit.md goes beside it")
    args = parser.parse_args()
    out, json_path = Path(args.out), Path(args.json)
    if out.exists() and not out.is_dir():
        parser.error(f"--out must be a folder, got the file {out}")
    if json_path.suffix != ".json" or json_path.is_dir():
        parser.error(f"--json must be a path ending in .json, got {json_path}")
    out.mkdir(parents=True, exist_ok=True)
    json_path.parent.mkdir(parents=True, exist_ok=True)

    with ProcessPoolExecutor() as pool:
        fitted, cost = fit(pool)
        defaults = SeaParameters()
        fitted_bw, defaults_bw = bandwidths(pool, fitted, CHECK_DT), bandwidths(pool, defaults, CHECK_DT)
        write_figure(pool, defaults, out / "sea_fit.png")
    rows = []
    for amplitude, f_fit, f_def in zip(AMPLITUDES, fitted_bw, defaults_bw, strict=True):
        low, high = band(amplitude)
        rows.append(
            {
                "amplitude": amplitude,
                "target": target(amplitude),
                "band": [low, high],
                "fitted": float(f_fit),
                "defaults": float(f_def),
                "fitted_inside": bool(low <= f_fit <= high),
                "defaults_inside": bool(low <= f_def <= high),
            }
        )
    rises = [
        {
            "amplitude": a,
            "fitted": rise_time(*step_response(fitted, a), a),
            "defaults": rise_time(*step_response(defaults, a), a),
            "thesis": THESIS_RISE_TIME,
        }
        for a in STEPS
    ]
    report = {
        "fitted": dataclasses.asdict(fitted),
        "defaults": dataclasses.asdict(defaults),
        "cost": cost,
        "stages_dt": [dt for dt, _ in STAGES],
        "check_dt": CHECK_DT,
        "bandwidth": rows,
        "rise_time": rises,
    }
    text = markdown(report)
    print(text)
    json_path.write_text(json.dumps(report, indent=2) + "\n")
    json_path.with_name("sea_fit.md").write_text(text)


if __name__ == "__main__":
    main()
