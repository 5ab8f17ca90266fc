"""python3 -m plot_run RUN_DIR: the same as scripts/plot_run.py RUN_DIR."""
import sys

from . import main

sys.exit(main())
