"""The problem catalogue written into docs/reference/catalogue.md (by ``benchmarks/paper_tables.py``): every
problem file with its choices, and for a variant (``extends:``) the keys it changes."""

from __future__ import annotations

from pathlib import Path

from .config import load_config, problem_data, variant_base


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def differences(path: Path) -> list[str]:
    """What a variant file changes of its base (resolved, key by dotted key; its choices and
    description aside): ``key: base value -> variant value``."""
    base = variant_base(path)
    assert base is not None  # called on variant files only
    b, v = _flat(problem_data(base)), _flat(problem_data(path))
    skip = {"choices", "description", "name", "extends"}
    return [
        f"`{k}`: {b.get(k, '(unset)')} -> {v.get(k, '(unset)')}"
        for k in sorted(set(b) | set(v))
        if k.split(".")[0] not in skip and b.get(k) != v.get(k)
    ]


def catalogue(problems: Path) -> str:
    """The docs' problem catalogue: every file in ``problems``, its kind, model, description
    and choices; a variant (``extends:``) with its differences from its base."""
    lines = [
        "## Problem catalogue",
        "",
        "Every file in `problems/`, with the choices it documents "
        "(where the paper is silent or garbled, the choice is made once, in the file, and kept "
        "everywhere). A variant (`extends: <base>.yaml`) is its base plus the changes listed.",
        "",
    ]
    for f in sorted(problems.glob("*.yaml")):
        cfg = load_config(f)
        lines.append(f"### `{f.name}` — {cfg.kind}, model `{cfg.model.name}`")
        lines.append("")
        base = variant_base(f)
        if base is not None:
            lines.append(
                f"Extends `{base.name}`; its description and choices hold except where stated. Differences from it:"
            )
            lines.append("")
            lines += [f"- {d}" for d in differences(f)]
            lines += ["", "Its own choices:", ""]
        else:
            lines.append(" ".join(cfg.description.split()))
            lines.append("")
        lines += [f"- {c}" for c in cfg.choices]
        lines.append("")
    return "\n".join(lines)
