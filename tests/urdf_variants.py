"""Random variants of the packaged URDFs (``dipm.urdf``, ``tulip.urdf``) for property tests.

A :class:`Variation` scales, per link, the mass (and with it the inertia), the length (joint
offsets to the next segment, CoM lever, push point, visuals; the inertia with its square), per
joint the effort and the range (both limits), and the foot's toe and heel edges.
:func:`write_variant` writes the result as a URDF that :func:`tulip_qp.model.load_robot` loads
(every required joint and frame kept: toe, heel, push; the ankle stays between heel and toe).
:func:`variations` is the hypothesis strategy, with the ranges of issue 10 (masses +-30 %,
lengths +-20 %, foot edges +-20 %) and, where the QP's joint-range rows are tight (issue 22),
efforts -30 % to +80 % (dipm's hip at 40 N m instead of 24 is +67 %) and joint ranges -40 % to
+20 %.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from hypothesis import strategies as st

from tulip_qp.model import URDF_DIR

MASS_RANGE = (0.7, 1.3)
LENGTH_RANGE = (0.8, 1.2)
EFFORT_RANGE = (0.7, 1.8)
JOINT_RANGE = (0.6, 1.2)
EDGE_RANGE = (0.8, 1.2)
#: The fixed joints of the foot's edges: scaled by the edge factors, not by the foot's length.
EDGES = {"toe_fixed": "toe", "heel_fixed": "heel"}


@dataclass(frozen=True)
class Variation:
    """Scale factors of one variant of ``base`` (``"dipm"`` or ``"tulip"``); missing names: 1."""

    base: str
    masses: dict[str, float] = field(default_factory=dict)
    lengths: dict[str, float] = field(default_factory=dict)
    efforts: dict[str, float] = field(default_factory=dict)
    ranges: dict[str, float] = field(default_factory=dict)
    toe: float = 1.0
    heel: float = 1.0


def _scale(element: ET.Element, key: str, factor: float) -> None:
    element.set(key, " ".join(f"{float(value) * factor:.9g}" for value in element.get(key).split()))


def write_variant(variation: Variation, directory: str | Path, name: str = "variant.urdf") -> Path:
    """Write the variant of ``variation.base`` as ``directory/name`` and return its path."""
    tree = ET.parse(URDF_DIR / f"{variation.base}.urdf")
    root = tree.getroot()
    for link in root.findall("link"):
        mass_factor = variation.masses.get(link.get("name"), 1.0)
        length_factor = variation.lengths.get(link.get("name"), 1.0)
        inertial = link.find("inertial")
        if inertial is not None:
            _scale(inertial.find("origin"), "xyz", length_factor)
            _scale(inertial.find("mass"), "value", mass_factor)
            inertia = inertial.find("inertia")
            for key in ("ixx", "iyy", "izz"):  # a body of the same shape: I ~ m l^2
                _scale(inertia, key, mass_factor * length_factor**2)
        for visual in link.findall("visual"):
            _scale(visual.find("origin"), "xyz", length_factor)
            cylinder, box = visual.find("geometry/cylinder"), visual.find("geometry/box")
            if cylinder is not None:
                _scale(cylinder, "length", length_factor)
            if box is not None and link.get("name") != "foot":  # a segment's box is long along z
                x, y, z = (float(value) for value in box.get("size").split())
                box.set("size", f"{x:.9g} {y:.9g} {z * length_factor:.9g}")
    parents = {joint.get("name"): joint.find("parent").get("link") for joint in root.findall("joint")}
    for joint in root.findall("joint"):
        joint_name = joint.get("name")
        if joint_name in EDGES:
            factor = variation.toe if EDGES[joint_name] == "toe" else variation.heel
        else:  # a joint sits on its parent link: the parent's length places it
            factor = variation.lengths.get(parents[joint_name], 1.0)
        _scale(joint.find("origin"), "xyz", factor)
        limit = joint.find("limit")
        if limit is not None:
            _scale(limit, "effort", variation.efforts.get(joint_name, 1.0))
            for side in ("lower", "upper"):
                _scale(limit, side, variation.ranges.get(joint_name, 1.0))
    path = Path(directory) / name
    tree.write(path, xml_declaration=True, encoding="unicode")
    return path


def _names(base: str) -> tuple[list[str], list[str], list[str]]:
    """Links with mass, links with a length (a joint on them or a CoM lever) and actuated joints of ``base``."""
    root = ET.parse(URDF_DIR / f"{base}.urdf").getroot()
    massive = [link.get("name") for link in root.findall("link") if link.find("inertial") is not None]
    segments = [name for name in massive if name != "foot"]  # the foot's extent is its edges
    joints = [joint.get("name") for joint in root.findall("joint") if joint.get("type") == "revolute"]
    return massive, segments, joints


def _factors(names: list[str], bounds: tuple[float, float]) -> st.SearchStrategy[dict[str, float]]:
    return st.fixed_dictionaries({name: st.floats(*bounds) for name in names})


@st.composite
def variations(draw: st.DrawFn, bases: tuple[str, ...] = ("dipm", "tulip")) -> Variation:
    """Hypothesis strategy: a random :class:`Variation` of one of ``bases`` (module docstring's ranges)."""
    base = draw(st.sampled_from(bases))
    massive, segments, joints = _names(base)
    return Variation(
        base=base,
        masses=draw(_factors(massive, MASS_RANGE)),
        lengths=draw(_factors(segments, LENGTH_RANGE)),
        efforts=draw(_factors(joints, EFFORT_RANGE)),
        ranges=draw(_factors(joints, JOINT_RANGE)),
        toe=draw(st.floats(*EDGE_RANGE)),
        heel=draw(st.floats(*EDGE_RANGE)),
    )
