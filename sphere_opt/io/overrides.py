"""``--set KEY.PATH=VALUE``: changes to a problem file's data before it is validated."""

from __future__ import annotations

import yaml


class OverrideError(ValueError):
    """A malformed override; the message is one line."""


def apply_overrides(data: dict, overrides) -> dict:
    """``data`` with each ``KEY.PATH=VALUE`` of ``overrides`` set (VALUE parsed as YAML, so
    ``bounds.tau=[-3,3]`` gives a list); intermediate mappings are created as needed."""
    out = dict(data)
    for item in overrides:
        key, sep, text = str(item).partition("=")
        parts = key.strip().split(".")
        if not sep or not all(parts):
            raise OverrideError(f"--set {item}: expected KEY.PATH=VALUE, e.g. collocation.intervals=50")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise OverrideError(f"--set {item}: invalid YAML value: {str(exc).splitlines()[0]}") from None
        node = out
        for k, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = {}
            elif not isinstance(child, dict):
                raise OverrideError(f"--set {item}: {'.'.join(parts[: k + 1])} is not a mapping")
            node[part] = child = dict(child)
            node = child
        node[parts[-1]] = value
    return out
