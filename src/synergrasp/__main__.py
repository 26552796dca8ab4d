"""``python -m synergrasp`` runs the command line."""

import sys

try:  # Ctrl-C while the command line is imported: one line, not a traceback
    from synergrasp.cli import main
except KeyboardInterrupt:
    print("synergrasp: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
