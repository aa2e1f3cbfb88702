"""``python -m tulip_qp`` runs the command line."""

import sys

from tulip_qp.cli import main

sys.exit(main())
