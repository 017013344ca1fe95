import sys

from samavatar.cli import main

sys.exit(main())
