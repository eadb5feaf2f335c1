"""``python -m pardem``: the command line (pardem.cli)."""
import sys

from pardem.cli import main

if __name__ == "__main__":
    sys.exit(main())
