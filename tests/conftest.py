"""Shared fixtures: the packaged robots, loaded once per test session; and how ``pytest -n`` shares out tests.

``tulip_qp`` (and with it Pinocchio) is imported in the fixtures, not here: under ``pytest -n`` the
controlling process loads this file too but runs no test, and need not wait for those imports,
except on a fresh clone, where it compiles the numba kernels once for every worker
(:func:`pytest_configure`).

Under ``pytest -n`` (pytest-xdist) each test goes to whichever worker is free, except the tests of
the modules in :data:`SHARED_SETUP`: those share expensive set-up (module-scoped fixtures, or the
push runs :mod:`viz_logs` simulates once per process), so each group runs in one worker, which
computes that set-up once. The groups are handed out first, the largest first; single tests then
fill both workers to the end.
"""

import os
import tempfile

import pytest
from hypothesis import settings

# every property test draws the same examples on every run and machine (a test that passes once passes
# always), stores nothing in .hypothesis/, and has no per-example deadline (a run takes what it takes)
settings.register_profile("tulip_qp", derandomize=True, database=None, deadline=None, print_blob=True)
settings.load_profile("tulip_qp")

# searches the command line runs store their brackets (tulip_qp.limit_cache): in the tests, in a folder
# of this process's own, so no test reads what another test, or an earlier run, stored in results/limits
os.environ["TULIP_QP_LIMITS_DIR"] = tempfile.mkdtemp(prefix="tulip_qp_limits_")

#: Groups of test modules that share expensive set-up (group name: module file names).
SHARED_SETUP = {
    "atlas": ("test_atlas.py",),  # a Dask LocalCluster and the grid's searches
    "simple-models": ("test_simple_models.py",),  # the command's two largest-impulse searches
    "foot-contact": ("test_foot_contact.py",),  # the tipping run two tests share
    "viz": (  # viz_logs's runs and the module fixtures built on them
        "test_plots.py",
        "test_viz_browser.py",
        "test_viz_cli.py",
        "test_viz_fall.py",
        "test_viz_foot.py",
        "test_viz_server.py",
    ),
}
_GROUP_OF = {module: group for group, modules in SHARED_SETUP.items() for module in modules}


#: Short runs that compile every numba kernel of the runs the tests make and cache it on disk
#: (``@njit(cache=True)``), in two groups that share no kernel and take about as long: the QP's (state,
#: observer, joint bounds, least squares, DAQP's two), the plan's, the compliant contact's and MuJoCo's;
#: the rigid contact's (its mode enumeration alone, with numba's least squares, takes 15 s). The simple
#: models' three are compiled by the one worker that runs their tests.
WARM_UP = (
    (
        ("qp", {}),
        ("mpc", {}),
        ("vmc-ankle", {"contact": "foot", "contact_model": "compliant"}),
        ("vmc-ankle", {"contact": "foot", "engine": "mujoco"}),
    ),
    (("vmc-ankle", {"contact": "foot"}),),
)
#: The kernels :data:`WARM_UP` compiles.
KERNELS = 13


def _warm_up(runs: tuple) -> None:
    """Simulate 2 ms of each (controller, config options) of ``runs`` on dipm."""
    from tulip_qp.controllers import make_controller
    from tulip_qp.model import load_robot
    from tulip_qp.push import GaussianPush
    from tulip_qp.simulation import SimulationConfig, simulate

    robot = load_robot("dipm")
    for controller, options in runs:
        config = SimulationConfig(**options)
        simulate(robot, make_controller(controller, robot), GaussianPush.from_impulse(1.0), config, duration=0.002)


def pytest_configure(config):
    """Under ``pytest -n``, compile the numba kernels once, before the workers start, when their cache
    is cold (a fresh clone): in two processes, one per group of :data:`WARM_UP` (25 s in one, 19 s in two), so that
    the workers load them instead of each compiling them at once."""
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    from concurrent.futures import ProcessPoolExecutor
    from importlib.util import find_spec
    from pathlib import Path

    package = Path(find_spec("tulip_qp").submodule_search_locations[0])
    if len(list(package.rglob("__pycache__/*.nbi"))) >= KERNELS:
        return
    with ProcessPoolExecutor(len(WARM_UP)) as pool:
        list(pool.map(_warm_up, WARM_UP))


@pytest.hookimpl(optionalhook=True)  # a hook of pytest-xdist: unknown, and unused, without it
def pytest_xdist_make_scheduler(config, log):
    """Each group of :data:`SHARED_SETUP` is one work unit, every other test its own."""
    from xdist.scheduler import LoadScopeScheduling

    class SharedSetupScheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            module = nodeid.split("::", 1)[0].rsplit("/", 1)[-1]
            return _GROUP_OF.get(module, nodeid)

    return SharedSetupScheduling(config, log)


@pytest.fixture(scope="session")
def dipm():
    from tulip_qp.model import load_robot

    return load_robot("dipm")


@pytest.fixture(scope="session")
def tulip():
    from tulip_qp.model import load_robot

    return load_robot("tulip")
