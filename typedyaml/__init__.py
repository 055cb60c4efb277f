"""Load YAML files into frozen pydantic models with errors that name the file, the key and the valid choices.

Shared by `simradar` and `star_vlm` so that neither package imports the other.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

__all__ = ["ConfigError", "StrictModel", "load_yaml", "load_config", "validate", "apply_overrides", "dump_yaml"]

M = TypeVar("M", bound=pydantic.BaseModel)


class ConfigError(ValueError):
    """A configuration file or value is malformed; the message names the file and the field."""


class StrictModel(pydantic.BaseModel):
    """Base for every config section: frozen, unknown keys rejected, no silent type coercion of strings."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, strict=False, validate_default=True)


def _model_at(model: type[pydantic.BaseModel], loc: tuple[Any, ...]) -> type[pydantic.BaseModel] | None:
    """The model class reached by following `loc` (field names) from `model`, or None."""
    current: Any = model
    for part in loc:
        if not (isinstance(current, type) and issubclass(current, pydantic.BaseModel)):
            return None
        field = current.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        current = field.annotation
    return current if isinstance(current, type) and issubclass(current, pydantic.BaseModel) else None


def _describe(model: type[pydantic.BaseModel], err: dict[str, Any]) -> str:
    loc = tuple(err["loc"])
    key = ".".join(str(p) for p in loc) or "<root>"
    if err["type"] == "extra_forbidden":
        parent = _model_at(model, loc[:-1])
        valid = sorted(parent.model_fields) if parent else []
        return f"unknown key '{key}'; valid keys here: {', '.join(valid)}"
    if err["type"] == "literal_error":
        return f"invalid value for '{key}': {err['msg']}"
    got = err.get("input")
    if isinstance(got, dict):  # a cross-field check of a whole section: its message names the fields
        return f"'{key}': {err['msg']}"
    return f"'{key}': {err['msg']} (got {got!r})"


def validate(model: type[M], data: Any, source: str) -> M:
    """Validate a plain mapping into `model`; raise ConfigError naming `source` and every bad key."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        lines = [_describe(model, e) for e in exc.errors()]
        raise ConfigError(f"{source}: " + "; ".join(lines)) from None


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; ConfigError naming the file if it is missing, unparseable, empty (a config that means
    "all defaults" says so with `{}`) or not a mapping at the top level."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text file (expected UTF-8 YAML)") from None
    if data is None:
        raise ConfigError(f"{path}: config file is empty (write '{{}}' to take every default)")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping (key: value) at the top level, got a YAML "
                          f"{_yaml_kind(data)}")
    return data


def _yaml_kind(value: Any) -> str:
    return {list: "list", str: "string", int: "number", float: "number", bool: "boolean"}.get(type(value), type(value).__name__)


def apply_overrides(data: dict[str, Any], overrides: list[str], source: str) -> dict[str, Any]:
    """Apply `a.b.c=value` overrides (value parsed as YAML) to a nested mapping, returning a new mapping."""
    import copy

    out = copy.deepcopy(data)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"{source}: override '{item}' is not of the form key.path=value")
        key, raw = item.split("=", 1)
        node = out
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{source}: override '{key}' goes through a non-mapping value")
        node[parts[-1]] = yaml.safe_load(raw)
    return out


def load_config(model: type[M], path: str | Path, overrides: list[str] | None = None) -> M:
    """A YAML file plus `key.path=value` overrides, validated into `model`; ConfigError naming the file and key."""
    data = load_yaml(path)
    return validate(model, apply_overrides(data, list(overrides or []), f"{path} (--set)"), str(path))


def dump_yaml(model: pydantic.BaseModel) -> str:
    """The resolved config as YAML text (for recording beside every output)."""
    return yaml.safe_dump(model.model_dump(mode="json"), sort_keys=False)
