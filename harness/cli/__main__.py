"""`python -m harness.cli` runs the graspbench command."""

import sys

from harness.cli.main import main

sys.exit(main())
