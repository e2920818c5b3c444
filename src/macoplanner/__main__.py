"""`python -m macoplanner VERB ...`: the same program as the `macoplanner` command."""

import sys

from macoplanner.cli import main

sys.exit(main())
