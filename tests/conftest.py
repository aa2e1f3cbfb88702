"""Shared fixtures: the packaged robots, loaded once per test session."""

import pytest

from tulip_qp.model import load_robot


@pytest.fixture(scope="session")
def dipm():
    return load_robot("dipm")


@pytest.fixture(scope="session")
def tulip():
    return load_robot("tulip")
