"""Allow ``python -m uvms``."""

import sys

from uvms.cli import main

sys.exit(main())
