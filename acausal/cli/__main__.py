"""``python -m acausal.cli``: the ``acausal`` command."""

import sys

from acausal.cli import main

sys.exit(main())
