"""YAML for case files and sweep specs, read so that what a user wrote is what runs.

- Duplicate keys at any depth are refused (PyYAML keeps the later value silently), naming the key
  and both lines.
- Anchors, aliases and merge keys (`&a`, `*a`, `<<:`) are refused: a case file is short and flat,
  and an alias expands without bound (measured: docs/performance.md, "Strict YAML").
- Scalars resolve by the YAML 1.2 core schema, not PyYAML's YAML 1.1: `07700` is 7700 (not the
  octal 4032), `1:04` is the text "1:04" (not the sexagesimal 64), `yes` / `on` are text (not
  true), `200.0e9` is a float; only `true` / `false` are booleans and `null` / `~` / empty null.
- At most MAX_BYTES are parsed; a larger file is refused before it is read.
Errors are StrictYAMLError with a one-line message (callers prefix the file name).
"""
import os
import re

import yaml

# Largest case file or sweep spec parsed [bytes]: the longest shipped spec is under 1 kB.
MAX_BYTES = 256 * 1024


class StrictYAMLError(ValueError):
    """What is wrong with the text, in one line."""


class _Resolver(yaml.resolver.BaseResolver):
    """The YAML 1.2 core schema's implicit scalar types."""


_CORE = [
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
    ("tag:yaml.org,2002:float",
     r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
     "-+0123456789."),
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:merge", r"^(?:<<)$", "<"),   # resolved only to be refused (construct_mapping)
]
for _tag, _regexp, _first in _CORE:
    _Resolver.add_implicit_resolver(_tag, re.compile(_regexp), list(_first))


class _Constructor(yaml.constructor.SafeConstructor):
    """SafeConstructor with YAML 1.2 numbers and booleans, and no duplicate keys."""

    def construct_yaml_int(self, node):
        text = self.construct_scalar(node)
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text, 10)

    def construct_yaml_float(self, node):
        text = self.construct_scalar(node).lower()
        if text.endswith(".inf"):
            return float("-inf") if text.startswith("-") else float("inf")
        if text == ".nan":
            return float("nan")
        return float(text)

    def construct_yaml_bool(self, node):
        return self.construct_scalar(node).lower() == "true"

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise StrictYAMLError(f"merge key '<<' at line {key_node.start_mark.line + 1}: not supported "
                                      f"(write the keys out)")
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:
                raise StrictYAMLError(f"line {key_node.start_mark.line + 1}: a key must be a plain value") from None
            if first is not None:
                raise StrictYAMLError(f"key {_short(key)!s} appears twice, at lines {first} and "
                                      f"{key_node.start_mark.line + 1} (which one is meant?)")
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


for _tag, _method in (("int", _Constructor.construct_yaml_int), ("float", _Constructor.construct_yaml_float),
                      ("bool", _Constructor.construct_yaml_bool)):
    _Constructor.add_constructor(f"tag:yaml.org,2002:{_tag}", _method)


class _Composer(yaml.composer.Composer):
    """A composer that refuses anchors and aliases."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise StrictYAMLError(f"anchor or alias at line {event.start_mark.line + 1}: not supported "
                                  f"(write the value out)")
        return super().compose_node(parent, index)


class _Loader(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, _Composer, _Constructor, _Resolver):
    def __init__(self, stream):
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        _Composer.__init__(self)
        _Constructor.__init__(self)
        _Resolver.__init__(self)


def _short(key, limit=60):
    text = key if isinstance(key, str) else repr(key)
    return repr(text if len(text) <= limit else text[:limit - 3] + "...")


def loads(text):
    """The value of one YAML document `text` (str), strictly read; StrictYAMLError otherwise."""
    if len(text) > MAX_BYTES:
        raise StrictYAMLError(f"larger than {MAX_BYTES // 1024} kB: not a case file")
    loader = None
    try:
        loader = _Loader(text)
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise StrictYAMLError(f"malformed YAML{where}") from None
    except RecursionError:
        raise StrictYAMLError("nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def load_file(path):
    """loads() of the file at `path`, its size checked before it is read; OSError / UnicodeDecodeError pass."""
    if os.path.getsize(path) > MAX_BYTES:
        raise StrictYAMLError(f"larger than {MAX_BYTES // 1024} kB: not a case file")
    with open(path, encoding="utf-8") as fh:
        return loads(fh.read(MAX_BYTES + 1))
