"""The physical limit of any controller: the largest push a torque history within the robot's limits survives.

Modules (one concept each):

- :mod:`~tulip_qp.optimal.settings`: what a bound is computed for (robot, hip mode, push, limits);
- :mod:`~tulip_qp.optimal.symbolic`: the chain's dynamics as CasADi expressions from the Pinocchio model;
- :mod:`~tulip_qp.optimal.problem`: the optimal-control problem, direct multiple shooting on the
  simulator's RK4, solved by IPOPT;
- :mod:`~tulip_qp.optimal.bound`: initial guesses, grid refinement, certification, onset sensitivity;
- :mod:`~tulip_qp.optimal.certify`: replay in the package's simulator under time-varying LQR;
- :mod:`~tulip_qp.optimal.cache`: stored bounds keyed by the URDF's hash and the push settings;
- :mod:`~tulip_qp.optimal.cli`: the ``tulip-qp bound`` command.

Only ``settings``, ``trajectory`` and ``cache`` work without CasADi (``pip install -e '.[bound]'``).
"""
