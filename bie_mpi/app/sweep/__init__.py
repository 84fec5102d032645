"""Parameter sweeps: the spec (spec.py), one task's solve (tasks.py), the local runner (runner.py),
gathering task files into curves (merge.py) and the command line (cli.py).
"""
