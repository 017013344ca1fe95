"""`python -m samavatar`: the same command line as `samavatar` (:mod:`samavatar.cli`)."""

import sys

from samavatar.cli import main

sys.exit(main())
