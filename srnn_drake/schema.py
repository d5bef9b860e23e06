"""Checking YAML data against a dataclass schema, naming every problem by its field path.

Drake's ``yaml_load_typed`` reports a bad key or value without saying where
it is ("could not convert string to float: 'eight'"). ``check_fields`` walks
the data first and raises ConfigError naming the path
(``obstacles[0].centre: unknown field; did you mean center?``). It accepts
exactly what the typed loader accepts: numbers as YAML numbers or numeric
strings, booleans as YAML booleans only.
"""

from __future__ import annotations

import dataclasses as dc
import difflib
import typing

from srnn_drake.core.errors import ConfigError


def check_fields(data: object, schema: object, path: str = "") -> None:
    """Raise ConfigError for the first key unknown to ``schema`` or value of the wrong type.

    ``schema`` is a dataclass or a type hint (``float``, ``list[float]``,
    ``Optional[int]``...); types it does not know are left to the loader.
    """
    if dc.is_dataclass(schema):
        _check_mapping(data, schema, path)
        return
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    if origin is typing.Union:
        if data is None and type(None) in args:
            return
        kinds = [a for a in args if a is not type(None)]
        if len(kinds) == 1:
            check_fields(data, kinds[0], path)
        return
    if origin is list:
        if not isinstance(data, list):
            raise ConfigError(f"{path}: expected a list, got {_shown(data)}")
        for i, item in enumerate(data):
            check_fields(item, args[0] if args else object, f"{path}[{i}]")
        return
    problem = _scalar_problem(data, schema)
    if problem:
        raise ConfigError(f"{path}: {problem}, got {_shown(data)}")


def _check_mapping(data: object, schema: type, path: str) -> None:
    where = f"{path}." if path else ""
    if not isinstance(data, dict):
        raise ConfigError(f"{path or 'scenario'}: expected a mapping of the fields of "
                          f"{schema.__name__}, got {_shown(data)}")
    hints = typing.get_type_hints(schema)
    fields = [f.name for f in dc.fields(schema)]
    for key, value in data.items():
        if key not in hints:
            close = difflib.get_close_matches(str(key), fields, n=1)
            hint = (f"did you mean {close[0]}?" if close
                    else f"allowed: {', '.join(fields)}")
            raise ConfigError(f"{where}{key}: unknown field; {hint}")
        check_fields(value, hints[key], f"{where}{key}")


def _scalar_problem(value: object, kind: object) -> str | None:
    """What is wrong with ``value`` for the scalar type ``kind`` (None: nothing)."""
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return None if ok or _converts(float, value) else "expected a number"
    if kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
        return None if ok or _converts(int, value) else "expected an integer"
    if kind is bool:
        return None if isinstance(value, bool) else "expected true or false"
    if kind is str:
        return None if isinstance(value, str) else "expected a string"
    return None


def _converts(kind: type, value: object) -> bool:
    if not isinstance(value, str):
        return False
    try:
        kind(value)
    except ValueError:
        return False
    return True


def _shown(value: object) -> str:
    """``value`` as the error shows it: a mapping or list by its kind, a scalar by repr."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return repr(value)
