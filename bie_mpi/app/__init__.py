"""The application: the problem set-up (Setting), the solve drivers, the memory model, the command
line and parameter sweeps. It drives config → bem → solve → results.
"""
