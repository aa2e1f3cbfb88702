"""Balance controllers, each one file; :func:`make_controller` builds one by name."""

from __future__ import annotations

from tulip_qp.controllers.base import MODES, Controller, ControllerStatus
from tulip_qp.controllers.vmc import VmcController
from tulip_qp.model import Robot

CONTROLLERS = ("vmc-ankle", "vmc-hip-ankle", "qp-ankle", "qp", "mpc-ankle", "mpc")


def make_controller(name: str, robot: Robot, **options) -> Controller:
    """Controller by name (see :data:`CONTROLLERS`); ``options`` go to its constructor.

    VMC options: ``gains`` (preset name or :class:`VmcGains`), ``dt``,
    ``icp_desired``, ``body_point``. QP options: ``gains`` (a :class:`QpSettings`, under the keyword
    the VMC's gains have), ``solver``, ``dt``, ``strict``, ``tasks``
    (:class:`tulip_qp.controllers.qp.QpController`'s: the caller's composition of the QP's tasks),
    ``hardware`` (a :class:`tulip_qp.qp.hardware_settings.DeclaredHardware`, from which the settings
    are derived)
    and any field of :class:`QpSettings` (e.g. ``icp_gain=10.0``), which overrides ``gains``. MPC
    options: those of the QP, and ``settings`` (a :class:`tulip_qp.controllers.mpc.MpcSettings`:
    the plan's and its tracking's) and ``record``.
    """
    if name in ("vmc-ankle", "vmc-hip-ankle"):
        return VmcController(robot, lunging=(name == "vmc-hip-ankle"), **options)
    if name in ("qp", "qp-ankle"):
        from tulip_qp.controllers.qp import QpController
        from tulip_qp.qp.settings import QpSettings

        keys = ("solver", "dt", "strict", "tasks", "hardware")
        arguments = {key: options.pop(key) for key in keys if key in options}
        gains = options.pop("gains", None) or QpSettings()
        return QpController(robot, hip_locked=(name == "qp-ankle"), gains=gains.with_(**options), **arguments)
    if name in ("mpc", "mpc-ankle"):
        from tulip_qp.controllers.mpc import MpcController
        from tulip_qp.qp.settings import QpSettings

        keys = ("solver", "dt", "strict", "settings", "record", "hardware")
        arguments = {key: options.pop(key) for key in keys if key in options}
        gains = options.pop("gains", None) or QpSettings()
        return MpcController(robot, hip_locked=(name == "mpc-ankle"), gains=gains.with_(**options), **arguments)
    raise ValueError(f"unknown controller '{name}' (known: {', '.join(CONTROLLERS)})")


__all__ = ["CONTROLLERS", "MODES", "Controller", "ControllerStatus", "VmcController", "make_controller"]
