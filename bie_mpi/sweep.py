"""`python -m bie_mpi.sweep ...`: parameter sweeps (bie_mpi.app.sweep.cli)."""
import sys

from bie_mpi.app.sweep.cli import main

if __name__ == "__main__":
    sys.exit(main())
