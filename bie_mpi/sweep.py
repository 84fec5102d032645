"""`python -m bie_mpi.sweep ...`: parameter sweeps (bie_mpi.app.sweep.cli)."""
import sys

from bie_mpi.app.sweep.cli import main

if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # `list | head`: the reader has gone, nothing to report
        sys.stderr.close()
        sys.exit(0)
