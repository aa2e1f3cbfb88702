"""Shared fixtures: the packaged robots, loaded once per test session.

``tulip_qp`` (and with it Pinocchio) is imported in the fixtures, not here: under ``pytest -n`` the
controlling process loads this file too but runs no test, and need not wait for those imports.
"""

import pytest


@pytest.fixture(scope="session")
def dipm():
    from tulip_qp.model import load_robot

    return load_robot("dipm")


@pytest.fixture(scope="session")
def tulip():
    from tulip_qp.model import load_robot

    return load_robot("tulip")
