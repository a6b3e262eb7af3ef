"""The ``--set KEY=VALUE`` options of the command lines (run, sweep, converge):
KEY=VALUE strings to a dict of bool, int, float or string values."""

from __future__ import annotations

from .errors import CaseError


def parse_value(text: str):
    """A --set value: bool, int, float or string."""
    t = text.strip()
    if t.lower() in ("true", "yes", "on"):
        return True
    if t.lower() in ("false", "no", "off"):
        return False
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def parse_sets(items) -> dict:
    """``["a.b=1", ...]`` -> ``{"a.b": 1, ...}``; an item without ``=`` is a CaseError."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise CaseError(f"--set {item!r}: expected KEY=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = parse_value(v)
    return out


def set_option(overrides: dict, key: str, value, option: str) -> None:
    """Put the value of a command-line option (``--max-steps``) under its case key
    (``numerics.max_steps``); the key given with ``--set`` as well is an error that
    names both, whatever the two values."""
    if key in overrides:
        raise CaseError(f"{option} {value} and --set {key}={overrides[key]!r} both set {key}: give only one of them")
    overrides[key] = value
