"""`python -m harness.cli` runs the graspbench command."""

import sys

from harness.cli import main

sys.exit(main())
