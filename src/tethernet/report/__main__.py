"""``python -m tethernet.report``: see :func:`tethernet.report.run.main`."""

import sys

from .run import main

sys.exit(main())
