"""`python -m bie_mpi case.yaml ...`: the command line (bie_mpi.app.cli)."""
import sys

from bie_mpi.app.cli import main

if __name__ == "__main__":
    sys.exit(main())
