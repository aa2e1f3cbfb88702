"""The thesis's reference numbers that the results are compared with, in one place.

Each constant is quoted from the thesis with the table or section it comes from. The thesis's
controller parameters (the gain Tables 7-2, 9-1 and 9-2) are in :mod:`tulip_qp.controllers.gains`,
its model parameters (masses, lengths, the rod's mass, the encoders' counts) beside their models.
"""

from __future__ import annotations

#: Table 5-5: largest forward push the IPM with ICP control recovers from (ankle strategy), N s.
THESIS_IPM_NS = 6.58
#: Table 5-5: largest forward push the IPFM with bang-bang flywheel recovers from (hip-ankle strategy), N s.
THESIS_IPFM_NS = 8.79
#: Table 5-5: the IPFM's improvement over the IPM, %.
THESIS_IMPROVEMENT_PCT = 33.6
#: Appendix A, eq. A-6: the impulse that tips the robot with locked joints over the toe, N s.
THESIS_LOCKED_JOINT_NS = 6.23

#: Table 7-3: largest allowable impulse of the DIPM simulation (Matlab, printed push model B-7d), N s.
THESIS_TABLE_7_3 = {"vmc-ankle": 7.82, "vmc-hip-ankle": 9.12}


def table_7_3_reference(model: str, controller: str, contact: str, frame, direction: int, sigma: float):
    """Table 7-3's limit (N s) where a search is the thesis's simulation (in either engine), else None.

    The thesis simulated the DIPM with its foot fixed, pushed forward at the trunk's CoM with
    its 80 ms push (:data:`tulip_qp.push.DEFAULT_SIGMA`); a free foot, another push point,
    direction or width is another experiment, and the table's figure is no reference for it.
    """
    from tulip_qp.push import DEFAULT_SIGMA

    same = (model, contact, frame, direction) == ("dipm", "fixed", "push", 1)
    return THESIS_TABLE_7_3.get(controller) if same and sigma == DEFAULT_SIGMA else None


#: Table 8-1: median measured rod impulse (N s) by release distance d_2 (m), hip-ankle strategy column.
TABLE_8_1 = {0.425: 3.3, 0.450: 3.5, 0.475: 3.7, 0.500: 3.9, 0.525: 4.1, 0.550: 4.3, 0.575: 4.5, 0.600: 4.6}
#: Table 8-1: the same for the ankle strategy column.
TABLE_8_1_ANKLE = {0.425: 3.3, 0.450: 3.6, 0.475: 3.7, 0.500: 3.9, 0.525: 4.1}

#: Table 9-3: the largest allowable impulse measured on TULip, N s.
THESIS_TABLE_9_3 = {"vmc-ankle": 3.9, "vmc-hip-ankle": 4.6}

#: Section 10-1-2: the ankle's torque step rise time, "caused by motor velocity saturation", about this (s).
THESIS_RISE_TIME = 0.1
