#!/usr/bin/python3
"""Plot one hopperdem run directory as PNG figures: /usr/bin/python3 scripts/plot_run.py RUN_DIR
[--out DIR]. The entry point by path (hopperdem plot runs it); the figures are the package
plot_run/ beside it, which `import plot_run` finds before this file (a package wins over a
module of the same name)."""
import sys

from plot_run import main

if __name__ == "__main__":
    sys.exit(main())
