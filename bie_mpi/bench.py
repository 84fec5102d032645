"""`python -m bie_mpi.bench ...`: the machine benchmark, benchmarks/machine.py of the source tree.

A thin entry point (the README, docs and the benchmark's own MPI workers call it by this name);
the benchmark code lives with the other benchmarks, outside the library.
"""
import os
import runpy
import sys

SCRIPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "benchmarks", "machine.py")


def main():
    if not os.path.isfile(SCRIPT):
        print(f"bie_mpi.bench: error: {SCRIPT} not found: the benchmark runs from a source checkout",
              file=sys.stderr)
        return 2
    sys.argv[0] = SCRIPT
    runpy.run_path(SCRIPT, run_name="__main__")
    return 0


if __name__ == "__main__":
    sys.exit(main())
