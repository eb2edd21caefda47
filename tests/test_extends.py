"""`extends:` in problem files: a variant is its base deep-merged with its own keys."""

from pathlib import Path

import pytest
import yaml

from sphere_opt.io.config import ConfigError, deep_merge, load_config, variant_base

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def test_deep_merge_merges_mappings_and_replaces_the_rest():
    base = {"a": {"x": 1, "y": {"p": 1, "q": 2}}, "l": [1, 2], "s": 1}
    out = deep_merge(base, {"a": {"y": {"q": 3}, "z": 4}, "l": [3], "s": None})
    assert out == {"a": {"x": 1, "y": {"p": 1, "q": 3}, "z": 4}, "l": [3], "s": None}
    assert base["a"]["y"]["q"] == 2  # the base is not changed


def _write(d: Path, name: str, data: dict) -> Path:
    (d / name).parent.mkdir(parents=True, exist_ok=True)
    (d / name).write_text(yaml.safe_dump(data))
    return d / name


def test_variant_relative_path_deep_merge_and_own_name(tmp_path):
    base = yaml.safe_load((PROBLEMS / "circle_4p5_offpath.yaml").read_text())
    _write(tmp_path, "base/circle.yaml", {**base, "name": "the_base"})
    f = _write(
        tmp_path,
        "variants/v.yaml",
        {
            "extends": "../base/circle.yaml",
            "bounds": {"tau": [0.0, 6.0]},
            "path": {"direction": "cw"},
            "collocation": {"intervals": 40},
        },
    )
    cfg = load_config(f)
    assert cfg.name == "v"  # a name identifies a file: not inherited
    assert cfg.bounds.tau == (0.0, 6.0) and cfg.path.direction == "cw"
    assert cfg.path.center == (2.0, -2.0) and cfg.path.radius == 4.5  # the rest of path kept
    assert cfg.collocation["intervals"] == 40 and list(cfg.collocation["warm_up"]) == base["collocation"]["warm_up"]
    assert variant_base(f) == (tmp_path / "base/circle.yaml").resolve()
    assert variant_base(tmp_path / "base/circle.yaml") is None


def test_missing_base_and_cycles_are_one_line_errors(tmp_path):
    f = _write(tmp_path, "v.yaml", {"extends": "nowhere.yaml", "kind": "optimize"})
    with pytest.raises(ConfigError, match=r"extends: .*nowhere.yaml: no such file") as e:
        load_config(f)
    assert "\n" not in str(e.value)
    _write(tmp_path, "a.yaml", {"extends": "b.yaml"})
    _write(tmp_path, "b.yaml", {"extends": "a.yaml"})
    with pytest.raises(ConfigError, match=r"extends: cycle a.yaml -> b.yaml -> a.yaml") as e:
        load_config(tmp_path / "a.yaml")
    assert "\n" not in str(e.value)
    _write(tmp_path, "self.yaml", {"extends": "self.yaml"})
    with pytest.raises(ConfigError, match="cycle"):
        load_config(tmp_path / "self.yaml")
    _write(tmp_path, "bad.yaml", {"extends": 3})
    with pytest.raises(ConfigError, match="must be a file name"):
        load_config(tmp_path / "bad.yaml")


def test_cli_reports_a_bad_base_in_one_line(tmp_path, capsys):
    from sphere_opt.cli import main

    f = _write(tmp_path, "v.yaml", {"extends": "nowhere.yaml"})
    assert main(["validate", str(f)]) != 0
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "no such file" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("name", ["circle_3p5_paper", "circle_4p5_offpath_paper", "circle_4p5_power_paper"])
def test_paper_variants_are_their_base_with_the_papers_bounds(name):
    f = PROBLEMS / f"{name}.yaml"
    base = variant_base(f)
    assert base is not None and base.name == name.removesuffix("_paper") + ".yaml"
    v, b = load_config(f), load_config(base)
    assert v.bounds.tau == (0.0, 6.0) and b.bounds.tau == (-6.0, 6.0)
    assert v.model == b.model and v.horizon == b.horizon and v.paper == b.paper
    # the same collocation mesh and settings; a variant may add warm-up stages (circle_3p5_paper's
    # continuation from the base's bounds, see its choices) and set an IPOPT option back to
    # IPOPT's default (circle_3p5_paper: the base's LOQO barrier oracle)
    strip = {"warm_up": (), "ipopt": {}}
    assert v.collocation.model_copy(update=strip) == b.collocation.model_copy(update=strip)
    changed = {k: x for k, x in v.collocation.ipopt.items() if b.collocation.ipopt.get(k) != x}
    assert changed in ({}, {"mu_oracle": "quality-function"})
    assert v.ga["knot_encoding"] == "sorted" and tuple(v.ga["knot_time_bounds"]) == (0.0, 30.0) and v.solver == "ga"


def test_catalogue_shows_each_variants_differences_from_its_base():
    from sphere_opt.io.catalogue import catalogue, differences

    diffs = differences(PROBLEMS / "circle_4p5_offpath_paper.yaml")
    assert "`bounds.tau`: [-6.0, 6.0] -> [0.0, 6.0]" in diffs and "`solver`: (unset) -> ga" in diffs
    assert not any(d.startswith(("`choices`", "`description`", "`name`")) for d in diffs)
    text = catalogue(PROBLEMS)
    assert "Extends `circle_4p5_offpath.yaml`" in text and "- `bounds.tau`: [-6.0, 6.0] -> [0.0, 6.0]" in text
