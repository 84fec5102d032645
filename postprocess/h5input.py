"""What the figure scripts share: the one-line input error, opening a result file (HDF5, or a
benchmark's JSON), the arguments of a benchmark's chart, the output folder, and the exit on bad input."""
import argparse
import json
import os
import sys

# The source tree; on sys.path, so that the scripts import its bie_mpi also where it is not installed.
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


class InputError(Exception):
    """A file a figure cannot be drawn from; str() is the one-line message."""


def open_h5(path):
    """The HDF5 file at `path`, open for reading, or InputError naming why not."""
    import h5py
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        return h5py.File(path, "r")
    except OSError:
        raise InputError(f"{path}: not an HDF5 file") from None


def open_json(path, keys, producer):
    """The JSON document at `path`, a mapping with the top-level `keys` (written by `producer`), or
    InputError naming why not."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        with open(path) as fh:
            data = json.load(fh)
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(f"{path}: not JSON") from None
    missing = [k for k in keys if not isinstance(data, dict) or k not in data]
    if missing:
        raise InputError(f"{path}: no {missing[0]!r}: not the output of {producer}")
    return data


def benchmark_chart_arguments(prog, doc, benchmark, argv=None):
    """The arguments `[JSON] [--out DIR]` of a chart of benchmarks/BENCHMARK.py's results: JSON
    defaults to benchmarks/results/BENCHMARK.json, DIR to docs/figures (of this source tree)."""
    p = argparse.ArgumentParser(prog=prog, description=doc.splitlines()[0])
    p.add_argument("json", nargs="?", default=os.path.join(ROOT, "benchmarks", "results", f"{benchmark}.json"))
    p.add_argument("--out", default=os.path.join(ROOT, "docs", "figures"), help="folder for the figures")
    return p.parse_args(argv)


def benchmark_chart_inputs(prog, doc, benchmark, load, argv=None):
    """(arguments, load(JSON)) of a chart of benchmarks/BENCHMARK.py's results (benchmark_chart_arguments),
    the output folder made; None on bad input, said in one line on stderr (fail)."""
    args = benchmark_chart_arguments(prog, doc, benchmark, argv)
    try:
        data = load(args.json)
        make_folder(args.out)
    except InputError as exc:
        fail(prog, exc)
        return None
    return args, data


def make_folder(path, option="--out"):
    """Create the output folder `path` (and its parents), or InputError naming why not."""
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot create ({exc.strerror})") from None


def fail(prog, message):
    """Print `prog: error: message` on stderr; the exit status of bad input (2)."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2
