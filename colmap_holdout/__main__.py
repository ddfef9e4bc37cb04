"""``python -m colmap_holdout``."""

import sys

try:
    from colmap_holdout.commands import run
except KeyboardInterrupt:  # Ctrl-C while the command loads: the usual one line, never a traceback
    sys.stderr.write("colmap-holdout: error: interrupted\n")
    sys.exit(130)

if __name__ == "__main__":
    run()
