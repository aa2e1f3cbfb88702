"""The atlas's grid: one :class:`AtlasJob` per combination of model, controller, push point, direction, gains.

A job is a plain, hashable record of its settings; :meth:`AtlasJob.sweep_job` turns it into the
largest-push search of :mod:`tulip_qp.sweep`. :func:`build_grid` checks every setting against the
robots before any search starts (messages name the command line's options), resolves each push
point's height above the hip, and records each URDF file's SHA-256, which keys the cache.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.controllers.gains import PRESETS
from tulip_qp.model import ModelError, Robot, load_robot, resolve_urdf
from tulip_qp.push import DEFAULT_SIGMA, DIRECTIONS, GaussianPush, PushApplicator, push_height
from tulip_qp.simulation import CONTACTS, ENGINES, SimulationConfig
from tulip_qp.sweep import SweepJob

#: Controllers that take a VMC gain preset (``--gain-sets``); the others run once per grid cell.
VMC_CONTROLLERS = ("vmc-ankle", "vmc-hip-ankle")


@dataclass(frozen=True)
class AtlasJob:
    """The settings of one largest-push search of the atlas (SI units).

    Attributes
    ----------
    model : str
        ``dipm``, ``tulip`` or a URDF path, as given.
    controller : str
        One of :data:`tulip_qp.controllers.CONTROLLERS`.
    push_point : str or float
        Where the push acts: a height above the hip in m (float) or a frame name (str), see
        :mod:`tulip_qp.push`.
    push_height_m : float
        The push point's height above the hip along the trunk (m); for a frame, its origin's.
    direction : int
        +1 forward, -1 backward.
    gains : str
        VMC gain preset (e.g. ``table-7-2``); ``""`` for the QP controllers, which take none.
    solver : str
        QP backend; ``""`` for the VMC controllers.
    sigma : float
        Width of the Gaussian push (s).
    step, maximum, tolerance : float
        The search's start-bracket width from the estimate, largest impulse and bisection tolerance (N s).
    contact, engine : str
        The simulator's foot model and physics engine (:class:`tulip_qp.simulation.SimulationConfig`).
    urdf_sha256 : str
        SHA-256 of the URDF file the job was built for; the worker refuses a different file.
    """

    model: str
    controller: str
    push_point: str | float
    push_height_m: float
    direction: int
    gains: str
    solver: str
    sigma: float
    step: float
    maximum: float
    tolerance: float
    contact: str
    engine: str
    urdf_sha256: str

    @property
    def direction_name(self) -> str:
        """``forward`` or ``backward``."""
        return next(name for name, sign in DIRECTIONS.items() if sign == self.direction)

    @property
    def label(self) -> str:
        """The controller, with its gain preset for a VMC: ``vmc-ankle table-7-2``, ``qp``."""
        return f"{self.controller} {self.gains}" if self.gains else self.controller

    def sweep_job(self) -> SweepJob:
        """The largest-push search of these settings."""
        options = (("gains", self.gains),) if self.gains else (("solver", self.solver),)
        return SweepJob(
            model=self.model,
            controller=self.controller,
            push_frame=self.push_point,
            sigma=self.sigma,
            direction=self.direction,
            controller_options=options,
            step=self.step,
            maximum=self.maximum,
            tolerance=self.tolerance,
            config=SimulationConfig(contact=self.contact, engine=self.engine),
        )


def urdf_sha256(model: str) -> str:
    """SHA-256 (hex) of the URDF file of a packaged model name or path."""
    return hashlib.sha256(resolve_urdf(model).read_bytes()).hexdigest()


def _unique(option: str, values: list, known: tuple | None = None) -> list:
    """``values`` if it is a non-empty list of distinct (and, with ``known``, known) values."""
    if not values:
        raise ValueError(f"{option} needs at least one value")
    for index, value in enumerate(values):
        if known is not None and value not in known:
            raise ValueError(f"{option} {value!r}: not one of {', '.join(known)}")
        if value in values[:index]:
            raise ValueError(f"{option} {value!r} is given twice")
    return values


def parse_push_point(token: str | float) -> str | float:
    """A ``--push-heights`` token as a push point: a number is a height in m (float), else a frame name."""
    height = push_height(token)
    return token if height is None else height


def height_above_hip(robot: Robot, point: str | float) -> float:
    """Height above the hip (m, along the trunk) of a push point on the trunk.

    Raises
    ------
    ValueError
        If the point is not on the trunk, or (:class:`~tulip_qp.model.ModelError`) not on the robot.
    """
    applicator = PushApplicator(robot, GaussianPush(0.0, frame=point))
    frame = robot.model.frames[applicator.frame_id]
    if frame.parentJoint != robot.trunk_joint:
        raise ValueError(f"frame '{point}' is not on the trunk (the child of 'hip_pitch')")
    return float(np.asarray(frame.placement.act(applicator.point))[2])


def build_grid(
    models: list[str],
    controllers: list[str],
    push_points: list[str | float],
    directions: list[str],
    gains: list[str],
    *,
    solver: str = "daqp",
    sigma: float = DEFAULT_SIGMA,
    step: float = 0.16,
    maximum: float = 20.0,
    tolerance: float = 0.01,
    contact: str = "fixed",
    engine: str = "pinocchio",
) -> list[AtlasJob]:
    """Every combination's job, in the order model, controller, gains, direction, push point.

    A VMC controller gets one job per gain preset, a QP controller one job per cell (its ``gains``
    and a VMC's ``solver`` are ``""``). Every robot is loaded, every controller built and every
    push point placed here, so a bad value stops before any search.

    Parameters
    ----------
    models, controllers, push_points, directions, gains
        The values of ``--models``, ``--controllers``, ``--push-heights`` (heights above the hip
        in m, as floats or strings, or frame names on the trunk), ``--directions`` (``forward``,
        ``backward``) and ``--gain-sets`` (VMC presets).
    solver
        QP backend of the QP controllers.
    sigma
        Gaussian push width (s).
    step, maximum, tolerance
        The search's start-bracket width from the estimate, largest impulse and bisection tolerance (N s).
    contact, engine
        The simulator's foot model and engine.

    Raises
    ------
    ValueError
        For any bad value, naming the command line's option and the value.
    """
    _unique("--models", models)
    _unique("--controllers", controllers, CONTROLLERS)
    _unique("--directions", directions, tuple(DIRECTIONS))
    _unique("--gain-sets", gains, tuple(PRESETS))
    _unique("--contact", [contact], CONTACTS)
    _unique("--engine", [engine], ENGINES)
    points = [parse_push_point(token) for token in push_points]
    _unique("--push-heights", points)
    # the search's own checks of sigma, step, maximum and tolerance, once, before any robot is loaded
    SweepJob(models[0], controllers[0], sigma=sigma, step=step, maximum=maximum, tolerance=tolerance)
    jobs = []
    for model in models:
        try:
            robot = load_robot(model)
            digest = urdf_sha256(model)
        except (ModelError, OSError) as error:
            raise ValueError(f"--models {model}: {error}") from error
        heights = {}
        for point in points:
            try:
                heights[point] = height_above_hip(robot, point)
            except ValueError as error:
                raise ValueError(f"--push-heights {point}: {error}") from error
        for controller in controllers:
            presets = gains if controller in VMC_CONTROLLERS else [""]
            if controller not in VMC_CONTROLLERS:
                try:
                    make_controller(controller, robot, solver=solver)
                except ValueError as error:
                    raise ValueError(f"--solver {solver}: {error}") from error
            for preset, direction, point in (
                (preset, direction, point) for preset in presets for direction in directions for point in points
            ):
                job = AtlasJob(
                    model=model,
                    controller=controller,
                    push_point=point,
                    push_height_m=round(heights[point], 9),
                    direction=DIRECTIONS[direction],
                    gains=preset,
                    solver="" if preset else solver,
                    sigma=float(sigma),
                    step=float(step),
                    maximum=float(maximum),
                    tolerance=float(tolerance),
                    contact=contact,
                    engine=engine,
                    urdf_sha256=digest,
                )
                jobs.append(job)
    return jobs
