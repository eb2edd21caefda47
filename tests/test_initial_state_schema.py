"""The ``initial_state`` schema comes from the models' own :attr:`Model.state_fields`: each
registered model's keys are exactly what the schema accepts for it, and a new model that
declares a new quantity needs no edit outside ``models/``."""

from __future__ import annotations

import numpy as np
import pytest

from sphere_opt.io.schema import InitialStateCfg, initial_state_cfg
from sphere_opt.models import MODELS, ModelEntry, StateField, build_model
from sphere_opt.models.planar import PlanarModel, planar_exact


@pytest.mark.parametrize("name", sorted(MODELS))
def test_schema_accepts_each_models_keys_and_state_from_takes_them(name):
    model = build_model(name)
    assert model.state_keys == frozenset(f.name for f in MODELS[name].kind.state_fields)
    assert model.state_keys <= set(InitialStateCfg.model_fields)
    spec = {f.name: 0.1 if f.size == 1 else [0.0] * f.size for f in model.state_fields}
    given = InitialStateCfg(**spec).model_dump(exclude_none=True)
    assert set(given) == model.state_keys
    assert model.state_from(given).shape == (model.nx,)


def test_schema_is_the_union_of_the_models_keys():
    union = {f.name for e in MODELS.values() for f in e.kind.state_fields}
    assert set(InitialStateCfg.model_fields) == union
    for f in (f for e in MODELS.values() for f in e.kind.state_fields):
        assert f"[{f.unit}]" in InitialStateCfg.model_fields[f.name].description


class _Toy(PlanarModel):
    """A model module's class declaring a quantity no registered model has."""

    state_fields = PlanarModel.state_fields + (StateField("beta", 2, "rad", "toy angles"),)


def test_a_new_models_new_key_needs_no_edit_outside_models():
    cfg = initial_state_cfg({**MODELS, "toy": ModelEntry(_Toy, planar_exact)})
    assert "beta" not in InitialStateCfg.model_fields
    assert cfg(beta=[0.1, 0.2]).beta == (0.1, 0.2)
    schema = cfg.model_json_schema()["properties"]["beta"]
    assert "[rad] toy angles (toy)" == schema["description"]
    with pytest.raises(ValueError):
        cfg(beta=[0.1])  # wrong size
    with pytest.raises(ValueError):
        cfg(beta=[0.1, np.inf])


def test_two_models_disagreeing_on_a_key_is_an_error():
    class Bad(PlanarModel):
        state_fields = (StateField("x", 1, "rad", "not a position"),)

    with pytest.raises(TypeError, match="'x'"):
        initial_state_cfg({**MODELS, "bad": ModelEntry(Bad, planar_exact)})
