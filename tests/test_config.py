"""Configs: TOML validated on load, every error one line naming file and field."""

import pytest
from pydantic import Field

from rockfill.config import ConfigModel, coerce_config, json_digest, load_config, validate_config, with_overrides
from rockfill.errors import InputError


class Platen(ConfigModel):
    velocity: float = Field(0.02, gt=0, description="[m/s]")


class Crush(ConfigModel):
    diameter: float = Field(gt=0)
    seed: int = 0
    platen: Platen = Platen()


def test_valid_config_loads(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("diameter = 7.5e-3\n[platen]\nvelocity = 0.1\n")
    cfg = load_config(Crush, p)
    assert cfg.diameter == 7.5e-3 and cfg.platen.velocity == 0.1


@pytest.mark.parametrize("text, expect", [
    ("diameter = -1\n", "c.toml, field 'diameter': input should be greater than 0 (got -1)"),
    ("diameter = 1\n[platen]\nvelocty = 1\n", "c.toml, field 'platen.velocty': unknown field"),
    ("seed = 1\n", "c.toml, field 'diameter': missing field"),
    ("diameter = 1\n[platen]\nvelocity = 'fast'\n", "field 'platen.velocity': input should be a valid number"),
    ("diameter = \n", "c.toml: malformed TOML"),
])
def test_bad_config_is_one_line(tmp_path, text, expect):
    p = tmp_path / "c.toml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_config(Crush, p)
    assert expect in str(info.value)
    assert "\n" not in str(info.value)


def test_overrides_are_validated():
    cfg = validate_config(Crush, {"diameter": 1.0})
    assert with_overrides(cfg, {"platen.velocity": 0.3}).platen.velocity == 0.3
    assert cfg.platen.velocity == 0.02
    with pytest.raises(InputError, match="platen.velocity"):
        with_overrides(cfg, {"platen.velocity": -1})
    with pytest.raises(InputError, match="unknown field"):
        with_overrides(cfg, {"platen.speed": 1})


def test_parse_overrides_literals_strings_and_bad_items():
    from rockfill.config import parse_overrides

    assert parse_overrides(["loading.final_stress=8e6", "breakage.criterion=q_oct",
                            "breakage.density_scaling=False"]) == {
        "loading.final_stress": 8e6, "breakage.criterion": "q_oct", "breakage.density_scaling": False}
    with pytest.raises(InputError, match="section.field=value"):
        parse_overrides(["loading.final_stress"])


def test_config_changes_names_fields_and_accepts_fields_added_later():
    import json

    from rockfill.config import config_changes

    class Out(ConfigModel):
        directory: str = "out"

    class Loading(ConfigModel):
        rate: float = 0.01
        max_particles: int | None = None  # a field "added by a later version"

    class Cfg(ConfigModel):
        loading: Loading = Loading()
        output: Out = Out()

    cfg = Cfg(loading=Loading(rate=0.02), output=Out(directory="a"))
    saved = json.loads(cfg.model_dump_json())
    assert config_changes(saved, cfg) == []
    # a checkpoint written before max_particles existed: the default is what it ran with
    del saved["loading"]["max_particles"]
    assert config_changes(saved, cfg) == []
    newer = Cfg(loading=Loading(rate=0.02, max_particles=10), output=Out(directory="a"))
    assert config_changes(saved, newer) == ["loading.max_particles"]
    other = Cfg(loading=Loading(rate=0.03), output=Out(directory="b"))
    assert config_changes(saved, other) == ["loading.rate", "output.directory"]
    assert config_changes(saved, other, ignore=("output",)) == ["loading.rate"]
    assert config_changes(saved, other, ignore=("output", "loading.rate")) == []


def test_coerce_config_takes_none_a_mapping_or_an_instance():
    class Cfg(ConfigModel):
        rate: float = Field(0.01, gt=0)

    assert coerce_config(Cfg, None, "test") == Cfg()
    assert coerce_config(Cfg, {"rate": 0.5}, "test").rate == 0.5
    c = Cfg(rate=0.2)
    assert coerce_config(Cfg, c, "test") is c
    with pytest.raises(InputError, match="rate"):
        coerce_config(Cfg, {"rate": -1}, "test")
    with pytest.raises(InputError, match="not a Cfg.*test.*config|test.*not a Cfg"):
        coerce_config(Cfg, "fast", "test")


def test_every_config_reads_toml_and_mappings(tmp_path):
    class Cfg(ConfigModel):
        rate: float = Field(0.01, gt=0)

    p = tmp_path / "c.toml"
    p.write_text("rate = 0.5\n")
    assert Cfg.from_toml(p).rate == 0.5 and Cfg.from_dict({"rate": 0.25}).rate == 0.25
    p.write_text("rate = -1\n")
    with pytest.raises(InputError, match="c.toml.*rate|rate.*c.toml"):
        Cfg.from_toml(p)


def test_json_digest_names_equal_objects_alike():
    import hashlib
    import json

    a, b = {"x": 1, "y": [1, 2]}, {"y": [1, 2], "x": 1}
    assert json_digest(a, 16) == json_digest(b, 16) and len(json_digest(a, 16)) == 16
    assert json_digest(a, 10) != json_digest({"x": 2, "y": [1, 2]}, 10)
    # the names written so far: sha256 of the sorted-key JSON (caches), sha1 (study rows)
    text = json.dumps(a, sort_keys=True).encode()
    assert json_digest(a, 16) == hashlib.sha256(text).hexdigest()[:16]
    assert json_digest(a, 10, "sha1") == hashlib.sha1(text).hexdigest()[:10]
