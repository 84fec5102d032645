"""Parameter sweeps: the spec (spec.py), whether a task file is what the spec asks (status.py), the
dry-run estimate (estimate.py), one task's solve (tasks.py), the local runner (runner.py), gathering
task files into curves (merge.py) and the command line (cli.py).
"""
