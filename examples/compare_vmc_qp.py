"""Main job: how hard can TULip be pushed, with the thesis's VMC, the QP and the MPC? The README's first command.

The same as ``tulip-qp compare`` (:mod:`tulip_qp.compare`, which says what it does; ``--help`` for the
options)::

    python examples/compare_vmc_qp.py [--models dipm tulip] [--controllers ...] [--no-playback] ...
"""

import sys

from tulip_qp.cli import main

if __name__ == "__main__":
    sys.exit(main(["compare", *sys.argv[1:]]))
