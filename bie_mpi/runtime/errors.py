"""One-line error messages (the CLI's contract: one line per failure)."""
import re


def one_line(exc):
    """`Type: message` on one line; a multi-line message (PETSc's traceback) keeps its first and last lines."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    if len(lines) > 1:
        last = re.sub(r"^\[\d+\]\s*", "", lines[-1])
        text = f"{lines[0]}: {last}"
    else:
        text = lines[0] if lines else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
