"""``python -m srnn_drake`` runs the command line."""

import sys

from srnn_drake.cli import main

sys.exit(main())
