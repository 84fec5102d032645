"""Case files: read YAML, apply `--set section.key=value` overrides, validate; dump the resolved case."""
import os

import yaml

from .schema import CaseError
from .validate import key_name, short_repr, validate


def apply_override(raw, item):
    """Apply one `section.key=value` override (value parsed as YAML) to the raw case dict."""
    if "=" not in item:
        raise CaseError(f"--set {short_repr(item)}: must be section.key=value")
    path, text = item.split("=", 1)
    parts = path.strip().split(".")
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except (yaml.YAMLError, RecursionError):
        raise CaseError(f"--set {short_repr(item)}: value is not valid YAML") from None
    if len(parts) == 1:
        raw[parts[0]] = value
    elif len(parts) == 2:
        if raw.get(parts[0]) is None:
            raw[parts[0]] = {}
        sec = raw[parts[0]]
        if not isinstance(sec, dict):
            raise CaseError(f"--set {short_repr(item)}: {key_name(parts[0])} is not a section")
        sec[parts[1]] = value
    else:
        raise CaseError(f"--set {short_repr(item)}: key must be section.key")
    return raw


def load_case(path, overrides=()):
    """Read, override and validate a case file; raise CaseError with a one-line message."""
    if not os.path.isfile(path):
        raise CaseError(f"case file {path!r}: not found")
    try:
        with open(path) as fh:
            raw = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise CaseError(f"case file {path!r}: malformed YAML{where}") from None
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise CaseError(f"case file {path!r}: cannot be read ({why})") from None
    except RecursionError:
        raise CaseError(f"case file {path!r}: nested too deeply") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise CaseError(f"case file {path!r}: must be a mapping of sections, got {type(raw).__name__}")
    for item in overrides:
        apply_override(raw, item)
    return validate(raw)


def dump(case):
    """The resolved case as YAML text (stored in every output file)."""
    return yaml.safe_dump(case, sort_keys=False)
