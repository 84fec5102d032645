"""Case files: read YAML, apply `--set section.key=value` overrides, validate; dump the resolved case."""
import os

import yaml

from . import strict_yaml
from .schema import CaseError
from .validate import key_name, short_repr, validate


def override(key, value):
    """The `section.key=value` text that sets `key` to the Python value `value` (YAML flow style)."""
    return f"{key}={yaml.safe_dump(value, default_flow_style=True).splitlines()[0]}"


def override_items(overrides):
    """`--set` texts from {"section.key": value} or ["section.key=value", ...] (None: none)."""
    if not overrides:
        return []
    if isinstance(overrides, dict):
        return [override(k, v) for k, v in overrides.items()]
    return list(overrides)


def apply_override(raw, item):
    """Apply one `section.key=value` override (value parsed as YAML) to the raw case dict."""
    if "=" not in item:
        raise CaseError(f"--set {short_repr(item)}: must be section.key=value")
    path, text = item.split("=", 1)
    parts = path.strip().split(".")
    try:
        value = strict_yaml.loads(text) if text.strip() else ""
    except strict_yaml.StrictYAMLError as exc:
        raise CaseError(f"--set {short_repr(item)}: value is not valid YAML ({exc})") from None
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


def read_yaml(path, what):
    """The strictly read YAML of a case file or sweep spec (config.strict_yaml); CaseError naming the file."""
    try:
        return strict_yaml.load_file(path)
    except strict_yaml.StrictYAMLError as exc:
        raise CaseError(f"{what} {short_repr(path)}: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise CaseError(f"{what} {short_repr(path)}: cannot be read ({why})") from None


def load_case(path, overrides=()):
    """Read, override and validate a case file; raise CaseError with a one-line message."""
    if not os.path.isfile(path):
        raise CaseError(f"case file {path!r}: not found")
    raw = read_yaml(path, "case file")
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
