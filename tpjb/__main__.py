"""``python -m tpjb``: the same as the ``tpjb`` command."""

import sys

from tpjb.cli import main

sys.exit(main())
