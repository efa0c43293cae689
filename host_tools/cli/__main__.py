"""``python -m gpcemu.cli``: the ``gpcemu`` command."""

import sys

from gpcemu.cli import main

sys.exit(main())
