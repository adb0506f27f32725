"""Configs: TOML validated on load, every error one line naming file and field."""

import pytest
from pydantic import Field

from rockfill.config import ConfigModel, load_config, validate_config, with_overrides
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
