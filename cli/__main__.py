"""`python -m cli`: the ./study command line (Dask worker processes re-import this module)."""
import sys

from cli.main import main

if __name__ == "__main__":
    sys.exit(main())
