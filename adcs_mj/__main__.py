"""``python -m adcs_mj``: the ``adcs-mj`` command (same options, same exit statuses)."""

import sys

from adcs_mj.cli import main

if __name__ == "__main__":
    sys.exit(main())
