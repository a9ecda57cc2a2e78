"""``python -m studies COMMAND``: our published studies (:mod:`studies.cli`)."""

import sys

from studies.cli import main

sys.exit(main())
