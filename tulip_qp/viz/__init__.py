"""Figures, playback pages and their assets (the page's JavaScript, CSS and HTML under ``assets/``)."""

from importlib.resources import files


def asset(name: str, **fills: str) -> str:
    """The text of the package file ``assets/<name>``, each ``@KEY@`` in it replaced by ``fills[KEY]``."""
    text = files("tulip_qp.viz").joinpath(f"assets/{name}").read_text(encoding="utf-8")
    for key, value in fills.items():
        text = text.replace(f"@{key}@", value)
    return text
