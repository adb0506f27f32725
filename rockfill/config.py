"""Simulation configs: TOML files validated on load by pydantic models.

A validation failure becomes one :class:`rockfill.errors.InputError` line naming the file, the
field (dotted path, e.g. ``agglomerate.ball_diameter``), the value and what is allowed. Models are
frozen (``ConfigModel``) so a validated config is never changed behind the run's back; sweeps
make variants with :func:`with_overrides`.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from rockfill.errors import InputError


class ConfigModel(BaseModel):
    """Base of every config section: frozen, unknown keys rejected (typos are errors)."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)

    @classmethod
    def from_toml(cls, path):
        """Read and validate a TOML config (one-line InputError naming the file and the field)."""
        return load_config(cls, path)

    @classmethod
    def from_dict(cls, data: dict, source: str = "<config>"):
        """Validate a mapping (one-line InputError naming the field)."""
        return validate_config(cls, data, source)


M = TypeVar("M", bound=ConfigModel)


def _first_error(exc: ValidationError, source: str) -> InputError:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err.get("loc", ()))
    msg = err.get("msg", "invalid value")
    value = err.get("input")
    if err.get("type") == "extra_forbidden":
        return InputError("unknown field", source=source, field=loc)
    if err.get("type") == "missing":
        return InputError("missing field", source=source, field=loc)
    if isinstance(value, dict):
        value = None
    return InputError(msg[0].lower() + msg[1:] if msg else "invalid value", source=source, field=loc, value=value)


def validate_config(model: type[M], data: dict, source: str = "<config>") -> M:
    """Validate a mapping against ``model``; raise a one-line InputError on the first problem."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, source) from None


def json_digest(obj, length: int, algorithm: str = "sha256") -> str:
    """The first ``length`` hex digits of the hash of ``obj`` as sorted-key JSON.

    Names what a config determines (a cache file, an ensemble row): equal configs, equal names.
    ``algorithm`` is any of :mod:`hashlib`'s; the names written so far use ``sha256`` for cached
    samples and ``sha1`` for study rows, and changing either renames every file already written.
    """
    import hashlib

    return hashlib.new(algorithm, json.dumps(obj, sort_keys=True).encode()).hexdigest()[:length]


def coerce_config(model: type[M], value, source: str) -> M:
    """``value`` as a validated ``model``: None → the defaults, a mapping → validated, an instance → itself.

    Anything else is a one-line InputError naming ``source`` and the field ``config``.
    """
    if value is None:
        return model()
    if isinstance(value, Mapping):
        return validate_config(model, dict(value), source)
    if not isinstance(value, model):
        raise InputError(f"not a {model.__name__}", source=source, field="config", value=type(value).__name__)
    return value


def load_config(model: type[M], path) -> M:
    """Read a TOML file and validate it against ``model``."""
    path = Path(path)
    if not path.exists():
        raise InputError("config file not found", source=path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"malformed TOML: {exc}", source=path.name) from None
    return validate_config(model, data, source=path.name)


def with_overrides(cfg: M, overrides: dict) -> M:
    """A validated copy of ``cfg`` with dotted-path overrides, e.g. ``{"loading.rate": 0.1}``."""
    data = cfg.model_dump()
    for key, value in overrides.items():
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            if p not in node or not isinstance(node[p], dict):
                raise InputError("unknown field in override", field=key)
            node = node[p]
        if parts[-1] not in node:
            raise InputError("unknown field in override", field=key)
        node[parts[-1]] = value
    return validate_config(type(cfg), data, source="override")


def parse_overrides(items) -> dict:
    """``["section.field=value", ...]`` (command-line ``--set``) → overrides for :func:`with_overrides`.

    Values are Python literals where they parse as one (``3``, ``1e-3``, ``True``, ``"q_cn"``),
    plain strings otherwise. An item without ``=`` is an InputError.
    """
    import ast

    out = {}
    for item in items:
        key, sep, value = str(item).partition("=")
        if not sep or not key.strip():
            raise InputError("override must be section.field=value", field="--set", value=item,
                             allowed="section.field=value")
        try:
            out[key.strip()] = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError):
            out[key.strip()] = value.strip()
    return out


def config_from_command_line(model: type[M], path=None, overrides=None) -> M:
    """The config of a command: the TOML at ``path`` (the model's defaults without one) with ``--set`` items."""
    cfg = model() if path is None else load_config(model, path)
    return with_overrides(cfg, parse_overrides(overrides)) if overrides else cfg


def config_changes(saved: dict, cfg: ConfigModel, *, ignore=()) -> list[str]:
    """Dotted fields in which ``cfg`` differs from a config saved as JSON (a checkpoint's).

    A field that the saved config lacks counts as unchanged where ``cfg`` holds its
    default: a later version of rockfill added it, and the run that wrote the checkpoint
    ran with that default. Fields listed in ``ignore`` (``"output"``, ``"run.max_strain"``),
    and everything below them, are skipped.
    """
    import json

    from pydantic import TypeAdapter

    changes: list[str] = []

    def walk(model: ConfigModel, old: dict, new: dict, prefix: str):
        for name, field in type(model).model_fields.items():
            path = prefix + name
            if path in ignore:
                continue
            value = getattr(model, name)
            if isinstance(value, ConfigModel) and isinstance(old.get(name), dict):
                walk(value, old[name], new[name], path + ".")
            elif name in old:
                if old[name] != new[name]:
                    changes.append(path)
            elif field.is_required() or new[name] != TypeAdapter(field.annotation).dump_python(
                    field.get_default(call_default_factory=True), mode="json"):
                changes.append(path)

    walk(cfg, saved, json.loads(cfg.model_dump_json()), "")
    return changes
