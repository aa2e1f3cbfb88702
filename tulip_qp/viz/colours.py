"""One colour per controller and per controller mode, shared by the plots and the 3D playback."""

from __future__ import annotations

#: Line/bar colour of each controller (matplotlib hex), the same in every figure and in the 3D labels.
CONTROLLER_COLOURS: dict[str, str] = {
    "vmc-ankle": "#1f77b4",
    "vmc-hip-ankle": "#ff7f0e",
    "qp-ankle": "#2ca02c",
    "qp": "#d62728",
    "mpc-ankle": "#17becf",
    "mpc": "#9467bd",
    "thesis": "#7f7f7f",
}

#: Colours for controllers not listed above, taken in order of first appearance.
FALLBACK_COLOURS = ("#8c564b", "#e377c2", "#bcbd22", "#393b79", "#637939")

#: Trunk colour of each controller mode (:data:`tulip_qp.controllers.base.MODES`); None keeps the URDF colour.
MODE_COLOURS: dict[str, str | None] = {
    "ankle": None,
    "lunge": "#9b30d9",
    "transition": "#f2c40f",
    "fallback": "#555555",
}

#: Trunk colour of a robot after its fall.
FALLEN_COLOUR = "#e0102f"

#: Marker colours: centre of mass, instantaneous capture point, centre of pressure, desired CoP, support polygon,
#: push, and a free foot's sole edge (heel or toe) while it carries normal force and once it has lifted.
MARKER_COLOURS: dict[str, str] = {
    "com": "#f5b800",
    "icp": "#222222",  # not the fallen trunk's red: the two must not be confused
    "cop": "#1750d0",
    "cop_desired": "#19b5c8",
    "support": "#3cb44b",
    "push": "#d01aa0",
    "ground_force": "#00796b",
    "hip_range": "#8a8a8a",
    "edge_carrying": "#17a317",
    "edge_lifted": "#ff3c1a",
}


def controller_colour(name: str, known: dict[str, str] | None = None) -> str:
    """Colour of controller ``name``: from :data:`CONTROLLER_COLOURS`, else a stable fallback.

    Parameters
    ----------
    name
        Controller name as logged (``RunLog.meta["controller"]``).
    known
        Optional mapping to which unknown names are added, so that several
        unknown controllers in one figure get distinct colours.
    """
    if name in CONTROLLER_COLOURS:
        return CONTROLLER_COLOURS[name]
    if known is None:
        return FALLBACK_COLOURS[sum(map(ord, name)) % len(FALLBACK_COLOURS)]
    if name not in known:
        known[name] = FALLBACK_COLOURS[len(known) % len(FALLBACK_COLOURS)]
    return known[name]


def hex_to_int(colour: str) -> int:
    """``"#rrggbb"`` as the integer three.js/meshcat expects."""
    return int(colour.lstrip("#"), 16)


def hex_to_rgb(colour: str) -> tuple[int, int, int]:
    """``"#rrggbb"`` as an (r, g, b) tuple of 0-255 integers."""
    value = hex_to_int(colour)
    return (value >> 16) & 255, (value >> 8) & 255, value & 255
