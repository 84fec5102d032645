"""What the plotting scripts share: matplotlib without a display, the output formats, saving a figure,
the CSV of the plotted numbers and the lines printed at the end."""
import csv
import os

from h5input import InputError, make_folder

FORMATS = ("png", "pdf", "svg")
DPI = 120


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def parse_formats(text):
    """'png,pdf' -> ['png', 'pdf'], or InputError naming what is allowed."""
    out = [s.strip().lower() for s in str(text).split(",") if s.strip()]
    bad = [s for s in out if s not in FORMATS]
    if not out or bad:
        raise InputError(f"--formats {text}: expected a comma-separated list of {', '.join(FORMATS)}")
    return out


def default_prefix(source, suffix):
    """SOURCE's folder / <SOURCE's stem>_<suffix>: the default output prefix of a figure of SOURCE."""
    stem = os.path.splitext(os.path.basename(source))[0]
    return os.path.join(os.path.dirname(os.path.abspath(source)), f"{stem}_{suffix}")


def save(fig, stem, formats, dpi=DPI):
    """Write fig to STEM.<ext> for each format; the paths written (InputError if one cannot be)."""
    make_folder(os.path.dirname(os.path.abspath(stem)))
    written = []
    for ext in formats:
        path = f"{stem}.{ext}"
        try:
            fig.savefig(path, dpi=dpi)
        except OSError as exc:
            raise InputError(f"{path}: cannot write ({exc.strerror or exc})") from None
        written.append(path)
    return written


def number(x):
    """A float in full precision (repr: reads back to the same double; 'nan' for NaN)."""
    return repr(float(x))


def write_csv(path, header, rows):
    """The plotted numbers as CSV (one header line); InputError if the file cannot be written."""
    make_folder(os.path.dirname(os.path.abspath(path)), "--csv")
    try:
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)
    except OSError as exc:
        raise InputError(f"--csv {path}: cannot write ({exc.strerror or exc})") from None
    return path


def report(prog, notes, written):
    """Print the notes (prefixed by the script's name) and every file written with its size."""
    for line in notes:
        print(f"{prog}: {line}")
    for path in written:
        print(f"wrote {path} ({os.path.getsize(path) / 1024:.0f} kB)")
