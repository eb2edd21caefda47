"""MkDocs hook: the reference pages' generated parts, rendered from the code at build time.

A page asks for a part with a line ``<!-- generated: NAME -->``; :data:`PARTS` maps each NAME to
the function that renders it:

* ``cli``: the help of ``sphere_opt.cli``'s argparse parser, every subcommand;
* ``problem-file``: the JSON Schema of problem files (``sphere_opt.io.config.json_schema``, what
  ``sphere-opt schema`` prints), one table per section with every key's type, default, unit
  and description;
* ``models``: each registered model's states, controls, ``initial_state`` keys and report
  quantities (the keys ``initial:`` and ``terminal:`` accept), with units;
* ``metrics``: the metrics of result.json, with units;
* ``csv-columns``: the columns of trajectory.csv, with units.

Rendering at build time (rather than committing generated pages) means the reference cannot
drift from the code: there is nothing to regenerate by hand, and ``mkdocs build --strict`` (run
by tests/test_docs.py) fails when a part cannot be rendered. Units of report quantities and
metrics, which the models do not carry, are in :mod:`quantities` beside this file; the test
checks that every quantity of every registered model has one.
"""

from __future__ import annotations

import logging
import os
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import quantities  # noqa: E402  (beside this file)

MARK = re.compile(r"^<!-- generated: ([a-z-]+) -->$", re.M)


# --- the command line ---------------------------------------------------------------------------


def cli() -> str:
    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width: make it fixed
    from sphere_opt.cli.parser import build_parser

    parser = build_parser()
    out = ["## sphere-opt", "", "```text", parser.format_help().rstrip(), "```", ""]
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        out += [f"## sphere-opt {name}", "", "```text", p.format_help().rstrip(), "```", ""]
    return "\n".join(out)


# --- the problem file ---------------------------------------------------------------------------


def _ref(node: dict) -> str | None:
    return node["$ref"].rsplit("/", 1)[-1] if "$ref" in node else None


def _type(node: dict, defs: dict) -> str:
    """A short type of a JSON Schema node: ``number > 0``, ``[number, number]``, ``ccw | cw``."""
    if (r := _ref(node)) is not None:
        return "section" if defs[r].get("properties") else r
    if "anyOf" in node:
        parts = [_type(n, defs) for n in node["anyOf"]]
        return " or ".join(dict.fromkeys(p for p in parts if p != "null")) + (" or null" if "null" in parts else "")
    if "oneOf" in node:
        return "profile (one section per type, below)"
    if "enum" in node:
        return " | ".join(f"`{v}`" for v in node["enum"])
    if "const" in node:
        return f"`{node['const']}`"
    t = node.get("type")
    if t == "array":
        if "prefixItems" in node:
            return "[" + ", ".join(_type(n, defs) for n in node["prefixItems"]) + "]"
        return f"list of {_type(node.get('items', {}), defs)}"
    if t == "object":
        keys = node.get("propertyNames", {}).get("enum")
        val = node.get("additionalProperties")
        val = _type(val, defs) if isinstance(val, dict) else "value"
        return f"map {{{', '.join(keys)}}} to {val}" if keys else f"map of {val}"
    bounds = [
        f"{op} {node[k]}"
        for k, op in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<"))
        if k in node
    ]
    return " ".join([t or "any", *bounds]).replace("integer", "int")


def _default(node: dict) -> str:
    if "default" not in node:
        return "required"
    d = node["default"]
    if isinstance(d, dict) and d and all(v is None for v in d.values()):
        return "—"
    return f"`{d}`" if d not in (None, {}, []) else ("`null`" if d is None else f"`{d}`")


UNIT = re.compile(r"\[([^\],]+)\]")  # a unit: brackets without a comma (``[0, T]`` is a value)


def _unit_and_text(desc: str) -> tuple[str, str]:
    """The unit in a description (its last ``[...]``, the convention of every Field) and the text."""
    m = list(UNIT.finditer(desc))
    if not m:
        return "", desc
    last = m[-1]
    return last.group(1), (desc[: last.start()] + desc[last.end() :]).strip().rstrip(":;,").strip()


def _cell(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def _section(title: str, node: dict, defs: dict, prefix: str, out: list[str], seen: set) -> None:
    props = node.get("properties", {})
    required = set(node.get("required", ()))
    rows, nested = [], []
    for key, p in props.items():
        target = _ref(p) or next((_ref(n) for n in p.get("anyOf", ()) if _ref(n)), None)
        section = bool(target and defs[target].get("properties"))
        desc = p.get("description") or ("see below" if section else "")
        unit, text = _unit_and_text(" ".join(desc.split()))
        default = "required" if key in required else ("—" if section else _default(p))
        rows.append(f"| `{prefix}{key}` | {_cell(_type(p, defs))} | {_cell(default)} | {_cell(unit)} | {_cell(text)} |")
        if target and defs[target].get("properties") and target not in seen:
            seen.add(target)
            nested.append((f"`{prefix}{key}`", defs[target], f"{prefix}{key}."))
        extra = [a.get("additionalProperties") for a in (p, *p.get("anyOf", ()))]
        for v in next((e["oneOf"] for e in extra if isinstance(e, dict) and "oneOf" in e), ()):
            d = defs[_ref(v)]
            kind = d["properties"]["type"].get("const") or d["properties"]["type"]["enum"][0]
            nested.append((f"`{prefix}{key}.<motor>` with `type: {kind}`", d, f"{prefix}{key}.<motor>."))
    out += [f"### {title}", ""]
    if node.get("description") and prefix:
        out += [" ".join(node["description"].split()), ""]
    out += ["| key | type | default | unit | description |", "|---|---|---|---|---|", *rows, ""]
    for sub_title, sub, sub_prefix in nested:
        _section(sub_title, sub, defs, sub_prefix, out, seen)


def problem_file() -> str:
    from sphere_opt.io.config import json_schema

    schema = json_schema()
    out: list[str] = []
    _section("Top-level keys", schema, schema["$defs"], "", out, set())
    return "\n".join(out)


# --- models, metrics, CSV columns ---------------------------------------------------------------


def models() -> str:
    from sphere_opt.models import MODELS, build_model

    out = []
    for name in MODELS:
        m = build_model(name)
        doc = " ".join((MODELS[name].build.__doc__ or "").split("\n\n")[0].split())  # the factory's summary
        out += [
            f"## `{name}`",
            "",
            doc,
            "",
            "**State** (the order of `Trajectory.x`, the `raw.*` columns):",
            "",
            "| state | unit |",
            "|---|---|",
        ]
        out += [f"| `{s}` | {u} |" for s, u in zip(m.state_names, m.state_units)]
        out += [
            "",
            "**Controls:** " + ", ".join(f"`{c}` [{u}]" for c, u in zip(m.control_names, m.control_units)),
            "",
            "**`initial_state:` keys** (the start; everything missing is rest with the pendulum down):",
            "",
            "| key | size | unit | meaning |",
            "|---|---|---|---|",
        ]
        out += [f"| `{f.name}` | {f.size} | {f.unit} | {f.description} |" for f in m.state_fields]
        out += [
            "",
            "**Report quantities**: the keys `initial:` and `terminal:` accept (a boundary condition on "
            "the quantity at t = 0 or T), the columns of trajectory.csv, `Trajectory.report`:",
            "",
            "| quantity | unit | meaning |",
            "|---|---|---|",
        ]
        for q in m.report_names:
            unit, meaning = quantities.REPORT[q]
            out.append(f"| `{q}` | {unit} | {meaning} |")
        steady = ", ".join(f"`{k}`" for k in m.steady)
        out += [
            "",
            f"`steady_arrival: true` sets {steady} to zero at T. Ground position: "
            f"{', '.join(f'`{g}`' for g in m.ground)}. Default collocation form: `{m.dynamics_form}`; "
            f"default torque profile: `{m.torque_profile}`; replay integrator: CVODES `{m.replay_method}`.",
            "",
        ]
    return "\n".join(out)


def metrics() -> str:
    rows = ["| metric | unit | meaning |", "|---|---|---|"]
    rows += [f"| `{k}` | {u} | {d} |" for k, (u, d) in quantities.METRICS.items()]
    return "\n".join(rows)


def csv_columns() -> str:
    from sphere_opt.models import build_model

    rows = ["| column | unit | meaning |", "|---|---|---|"]
    rows += [
        f"| `{c}` | {quantities.REPORT[c][0]} | {quantities.REPORT[c][1]} |"
        for c in ("t", *build_model("full_3d").report_names)
    ]
    return "\n".join(rows)


PARTS = {"cli": cli, "problem-file": problem_file, "models": models, "metrics": metrics, "csv-columns": csv_columns}


def render(markdown: str) -> str:
    """``markdown`` with every ``<!-- generated: NAME -->`` line replaced by its part."""
    return MARK.sub(lambda m: PARTS[m.group(1)](), markdown)


# --- the hook ------------------------------------------------------------------------------------


class _UnitsAreNotLinks(logging.Filter):
    """Docstrings write units in brackets (``[s]``, ``[N m]``), which Markdown reads as
    reference links and mkdocs-autorefs reports as missing targets; a real cross-reference is a
    dotted Python path, so only targets without a dot are dropped."""

    def filter(self, record: logging.LogRecord) -> bool:
        m = re.search(r"Could not find cross-reference target '([^']*)'", record.getMessage())
        return not (m and "." not in m.group(1))


def on_config(config):
    for name in ("mkdocs.plugins.mkdocs_autorefs", "mkdocs_autorefs"):
        logging.getLogger(name).addFilter(_UnitsAreNotLinks())
    return config


def on_page_markdown(markdown, page, config, files):
    return render(markdown)
