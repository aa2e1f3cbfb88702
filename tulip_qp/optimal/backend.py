"""CasADi and its IPOPT plugin, imported once, with the message that says how to install them when missing."""

from __future__ import annotations

#: What ``tulip-qp bound`` prints when CasADi is not installed.
CASADI_MISSING = "tulip-qp bound needs CasADi: pip install -e '.[bound]'"
#: What it prints when CasADi is there but without its IPOPT plugin.
IPOPT_MISSING = (
    "tulip-qp bound needs IPOPT, and this CasADi build has no IPOPT plugin: pip install -e '.[bound]' "
    "installs the PyPI casadi wheel, which includes it"
)


def require_casadi():
    """The ``casadi`` module; ImportError with :data:`CASADI_MISSING` when it is not installed."""
    try:
        import casadi
    except ImportError as error:
        raise ImportError(CASADI_MISSING) from error
    return casadi


def require_ipopt():
    """The ``casadi`` module, checked to have IPOPT; ImportError with :data:`IPOPT_MISSING` otherwise."""
    casadi = require_casadi()
    if not casadi.has_nlpsol("ipopt"):
        raise ImportError(IPOPT_MISSING)
    return casadi
