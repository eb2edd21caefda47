"""Fuzzing the problem-file loader (Hypothesis): random YAML documents, random text, and random
mutations of every file in problems/. ``load_problem`` either accepts a file or raises
:class:`~sphere_opt.io.config.ConfigError`; anything else (a KeyError, a CasADi error, a
RecursionError, a hang) is a bug. Examples are bounded so that the file runs in seconds."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphere_opt.io.config import ConfigError, load_problem

PROBLEMS = sorted((Path(__file__).resolve().parents[1] / "problems").glob("*.yaml"))
FUZZ = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

KEYS = [
    "kind",
    "model",
    "name",
    "horizon",
    "T",
    "terminal",
    "initial",
    "bounds",
    "tau",
    "path",
    "objective",
    "torques",
    "tau1",
    "type",
    "final_time",
    "solver",
    "ga",
    "collocation",
    "x",
    "v",
    "radius",
    "center",
]
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True),
    st.text(max_size=12),
    st.sampled_from(["optimize", "simulate", "full_3d", "planar_exact", "constant", "circle", "ga", "collocation"]),
)
documents = st.recursive(
    scalars,
    lambda kids: st.one_of(
        st.lists(kids, max_size=4),
        st.dictionaries(st.one_of(st.sampled_from(KEYS), st.text(max_size=6)), kids, max_size=5),
    ),
    max_leaves=25,
)


def _load(data: bytes | str) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "p.yaml"
        if isinstance(data, str):
            p.write_text(data)
        else:
            p.write_bytes(data)
        try:
            load_problem(p)
        except ConfigError as exc:
            assert "\n" not in str(exc).strip(), str(exc)


@FUZZ
@given(documents)
def test_random_documents(doc):
    _load(yaml.safe_dump(doc))


@FUZZ
@given(
    st.builds(
        dict,
        kind=st.sampled_from(["optimize", "simulate"]),
        model=st.fixed_dictionaries({"name": st.sampled_from(["full_3d", "planar_exact", "planar_small_angle"])}),
    ),
    st.dictionaries(st.sampled_from(KEYS), documents, max_size=4),
)
def test_random_documents_near_the_schema(base, more):
    _load(yaml.safe_dump({**base, **more}))


@FUZZ
@given(st.one_of(st.text(max_size=200), st.binary(max_size=200)))
def test_random_text(text):
    _load(text)


def _mutate(text: str, data) -> str:
    lines = text.splitlines(keepends=True)
    for _ in range(data.draw(st.integers(1, 3))):
        op = data.draw(st.sampled_from(["delete", "insert", "duplicate", "swap", "number", "truncate"]))
        if not lines:
            break
        i = data.draw(st.integers(0, len(lines) - 1))
        if op == "delete":
            del lines[i]
        elif op == "insert":
            pos = data.draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:pos] + data.draw(st.text(min_size=1, max_size=5)) + lines[i][pos:]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = data.draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "number":
            new = data.draw(
                st.sampled_from(
                    [".inf", "-.inf", ".nan", "0", "-1", "1e308", "1.0e+12", "1e-300", "[]", "{}", "null", "true", "''"]
                )
            )
            lines[i] = "".join(new if c.isdigit() else c for c in lines[i])
        else:
            lines[i] = lines[i][: data.draw(st.integers(0, len(lines[i])))]
    return "".join(lines)


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
@settings(max_examples=15, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_mutations_of_problem_files(path, data):
    _load(_mutate(path.read_text(), data))
