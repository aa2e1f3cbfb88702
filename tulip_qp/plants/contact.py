"""Compliant heel/toe contact of a flat foot with flat ground: unilateral, Coulomb friction with stiction.

Each sole edge (heel and toe, the URDF frames) is a contact point on the
ground plane ``z = sole_z``. With the point's penetration ``d = sole_z - z``
(m) and its world velocity ``(xdot, zdot)``:

- normal force (Kelvin-Voigt, unilateral): ``f_z = max(0, k d - c zdot)`` for
  ``d > 0``, else 0. The damper may not pull, so the ground only pushes;
- tangential force (spring-damper to a stiction anchor ``x_a`` set where the
  point touched down): ``f_x = -k_t (x - x_a) - c_t xdot``, clipped to the
  Coulomb cone ``|f_x| <= mu f_z``. When it is clipped the point slides and
  the anchor is dragged along (:meth:`CompliantContact.slide_anchors`), so the
  stored tangential spring energy is dissipated, never returned as a gain.

The contact therefore only dissipates: springs return at most what they
stored, dampers and sliding take energy out (tested). Why this model rather
than a rigid time-stepping contact: the QP must stand on compliant contacts
(real feet and MuJoCo's soft contacts are compliant), a stiffness is a
parameter that can be swept, and the RK4 integrator of the fixed-foot mode is
kept. Defaults (``k = k_t = 2e5`` N/m, ``c = c_t = 300`` N s/m per point)
give a static sinking of about 0.45 mm under TULip's weight, a vertical mode
of the robot on its foot near 24 Hz and a foot-only mode near 180 Hz (0.3 kg
foot): RK4 at 0.25 ms (4 substeps per 1 ms control step) resolves both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from tulip_qp.validation import fields_checked


@njit(cache=True)
def point_forces(points, velocities, anchors, ground_z, stiffness, damping, tangential_stiffness,
                 tangential_damping, friction, forces, sliding):  # fmt: skip
    """The module docstring's forces of each point into ``forces`` (N) and ``sliding``; NaN anchor: none yet.

    Compiled (numba): in Python this was a third of a compliant free-foot step, four times a step.
    """
    for i in range(2):
        depth = ground_z - points[i, 1]
        if depth <= 0.0:
            continue
        normal = max(0.0, stiffness * depth - damping * velocities[i, 1])
        anchor = points[i, 0] if np.isnan(anchors[i]) else anchors[i]
        tangential = -tangential_stiffness * (points[i, 0] - anchor) - tangential_damping * velocities[i, 0]
        limit = friction * normal
        if abs(tangential) > limit:
            tangential = limit if tangential > 0.0 else -limit
            sliding[i] = True
        forces[i, 0] = tangential
        forces[i, 1] = normal


@dataclass(frozen=True)
@fields_checked("contact", 0, strict_minimum=True)
class ContactParameters:
    """Per-point contact constants (SI): normal and tangential stiffness (N/m) and damping (N s/m), mu (-)."""

    stiffness: float = 2e5
    damping: float = 300.0
    tangential_stiffness: float = 2e5
    tangential_damping: float = 300.0
    friction: float = 0.7


class CompliantContact:
    """Forces of the heel and toe points (module docstring); keeps the two stiction anchors."""

    def __init__(self, parameters: ContactParameters, ground_z: float) -> None:
        self.parameters = parameters
        self.ground_z = ground_z
        self.anchors = np.full(2, np.nan)  # x of each point's stiction anchor (m), NaN while in the air

    def reset(self, points_x: np.ndarray) -> None:
        """Anchors at the points' current x (a foot resting on the ground, no tangential preload)."""
        self.anchors = np.array(points_x, dtype=float)

    def forces(self, points: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World forces ``[[f_x, f_z], ...]`` (N) of the ground on the points, and which points slide.

        ``points`` and ``velocities`` are ``[[x, z], ...]`` (m, m/s) of heel and toe.
        """
        p = self.parameters
        forces = np.zeros((2, 2))
        sliding = np.zeros(2, dtype=np.bool_)
        point_forces(
            points, velocities, self.anchors, self.ground_z, p.stiffness, p.damping,
            p.tangential_stiffness, p.tangential_damping, p.friction, forces, sliding,
        )  # fmt: skip
        return forces, sliding

    def stored_energy(self, points: np.ndarray) -> float:
        """Elastic energy (J) in the normal and tangential springs of the points in contact."""
        p = self.parameters
        energy = 0.0
        for i in range(2):
            depth = self.ground_z - points[i, 1]
            if depth > 0.0:
                energy += 0.5 * p.stiffness * depth**2
                if not np.isnan(self.anchors[i]):
                    energy += 0.5 * p.tangential_stiffness * (points[i, 0] - self.anchors[i]) ** 2
        return energy

    def slide_anchors(self, points: np.ndarray, velocities: np.ndarray) -> None:
        """After a time step: release the anchors of points in the air, drag those that slide.

        A sliding point's anchor moves to where the tangential spring-damper force equals the
        cone limit, ``x_a = x + (f_x + c_t xdot) / k_t``; a new touch-down sets it at the point.
        """
        p = self.parameters
        forces, sliding = self.forces(points, velocities)
        for i in range(2):
            if self.ground_z - points[i, 1] <= 0.0:
                self.anchors[i] = np.nan
            elif np.isnan(self.anchors[i]):
                self.anchors[i] = points[i, 0]
            elif sliding[i]:
                self.anchors[i] = points[i, 0] + (forces[i, 0] + p.tangential_damping * velocities[i, 0]) / (
                    p.tangential_stiffness
                )
