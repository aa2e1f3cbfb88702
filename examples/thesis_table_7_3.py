"""Thesis Table 7-3 (largest allowable impulse of the VMC controllers) with correct physics and with the thesis's typos.

Three settings on dipm.urdf with the Table 7-2 gains, push at the trunk CoM:

(a) correct physics: horizontal force at the trunk CoM, CoP limited with the true F_z;
(b) the thesis's printed push model (Appendix B-7d), CoP limited with the true F_z;
(c) (b) plus the thesis's eq. (7-2) CoP limit with F_z = m g.

and (a) on tulip.urdf with the push at the ``push`` frame (0.365 m above the hip).

Run: ``python examples/thesis_table_7_3.py [--json PATH] [--workers N]``.
"""

from __future__ import annotations

import argparse

from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import SweepJob, run_sweep, write_json
from tulip_qp.thesis import THESIS_TABLE_7_3

SETTINGS = {
    "a": ("dipm", "force", "true-fz"),
    "b": ("dipm", "thesis-printed", "true-fz"),
    "c": ("dipm", "thesis-printed", "thesis-mg"),
    "tulip": ("tulip", "force", "true-fz"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", default=None, help="write all results as a JSON list")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    args = parser.parse_args()
    jobs, labels = [], []
    for label, (model, push_model, cop_limit) in SETTINGS.items():
        for controller in ("vmc-ankle", "vmc-hip-ankle"):
            jobs.append(
                SweepJob(
                    model, controller, push_model=push_model, step=0.5, config=SimulationConfig(cop_limit=cop_limit)
                )
            )
            labels.append(label)
    results = run_sweep(jobs, workers=args.workers)
    print("| setting | model | push model | CoP limit | vmc-ankle [N s] | vmc-hip-ankle [N s] | gain |")
    print("|---|---|---|---|---|---|---|")
    for label, (model, push_model, cop_limit) in SETTINGS.items():
        ankle, hip = (r for r, lab in zip(results, labels, strict=True) if lab == label)
        gain = 100.0 * (hip.max_impulse_Ns / ankle.max_impulse_Ns - 1.0)
        print(
            f"| ({label}) | {model} | {push_model} | {cop_limit} | {ankle.max_impulse_Ns:.2f} | "
            f"{hip.max_impulse_Ns:.2f} | {gain:+.1f} % |"
        )
    ankle, hip = THESIS_TABLE_7_3["vmc-ankle"], THESIS_TABLE_7_3["vmc-hip-ankle"]
    gain = 100.0 * (hip / ankle - 1.0)
    print(f"| thesis Table 7-3 | DIPM (Matlab) | B-7d | m g | {ankle:.2f} | {hip:.2f} | {gain:+.1f} % |")
    if args.json:
        write_json(results, args.json)


if __name__ == "__main__":
    main()
