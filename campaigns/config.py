"""The one settings reader: a TOML table into a frozen dataclass, with one error style.

Every settings file of the project (``campaign.toml``, ``campaigns/compare/tolerances.toml``, the
``--settings`` files of the scripts) is read here, and ``campaign.toml`` is written here:

* :func:`read_toml` parses a file; :func:`settings_from_table` builds a dataclass from one
  of its tables; :func:`load_settings` does both for a file holding one table.
* :func:`table_to_toml` writes a dataclass as ``[name]`` with every field (defaults
  included) and each nested dataclass as a ``[name.field]`` sub-table, so that
  ``settings_from_table(cls, read_toml(...)[name], ...) == obj``.

The contract of :func:`settings_from_table`, for a table ``[name]`` of file ``source``:

* a key that is no field (or a field the caller fixes, ``fixed``) is an error;
* a field without a default that is missing is an error; a missing field with a default
  keeps it;
* a ``float`` field takes an integer (``5`` is ``5.0``); an ``int`` field takes no float; a
  ``bool`` field takes ``true``/``false`` only; a ``str`` field a string;
* a ``tuple[...]`` field takes a list (``[1, 2]`` is ``(1.0, 2.0)`` for ``tuple[float, ...]``);
* a dataclass field takes a sub-table ``[name.field]``, read by the same rules;
* the dataclass's own check (``ValueError`` from ``__post_init__``) is re-raised as one line.

Every error is a :class:`SettingsError` of one line, ``SOURCE: [TABLE] KEY: what is
wrong`` (the file, the table and the key; for the dataclass's own check, its message).

The module needs nothing but the standard library, so that any package's command line can
read its settings with it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

__all__ = ["SettingsError", "read_toml", "settings_from_table", "load_settings",
           "table_to_toml"]

T = TypeVar("T")


class SettingsError(ValueError):
    """A settings file is unreadable or malformed, or a setting is unknown or out of range
    (a user mistake: one line naming the file, the table and the key)."""


def read_toml(path: str | Path) -> dict:
    """The TOML document at ``path``.

    Raises
    ------
    SettingsError
        ``PATH: cannot read (...)`` or ``PATH: not valid TOML (...)``.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SettingsError(f"{path}: no such file") from None
    except OSError as exc:
        raise SettingsError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise SettingsError(f"{path}: not valid TOML (not UTF-8 text)") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SettingsError(f"{path}: not valid TOML ({exc})") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _describe(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "a list"
    return repr(value)


def _coerce(hint: Any, value: Any, where: str, source: str) -> Any:
    """``value`` (from TOML) as the field type ``hint`` wants; SettingsError if it cannot."""
    def bad(expected: str) -> SettingsError:
        return SettingsError(f"{source}: {where}: expected {expected}, got {_describe(value)}")

    origin = typing.get_origin(hint)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise bad("a number")
        return float(value)
    if hint is bool:
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("an integer")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise bad("a string")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise bad("a list")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{where}[{i}]", source)
                         for i, v in enumerate(value))
        if len(args) != len(value):
            raise bad(f"a list of {len(args)}")
        return tuple(_coerce(a, v, f"{where}[{i}]", source)
                     for i, (a, v) in enumerate(zip(args, value)))
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):  # the first member the value fits
            try:
                return _coerce(arg, value, where, source)
            except SettingsError:
                continue
        raise bad(" or ".join(getattr(a, "__name__", str(a)) for a in typing.get_args(hint)))
    return value  # a type this reader does not know: the dataclass checks it


def settings_from_table(cls: type[T], table: Any, *, source: str, name: str,
                        fixed: Mapping[str, Any] | None = None) -> T:
    """``cls(**table)`` by the rules of the module docstring.

    Parameters
    ----------
    cls : dataclass type
        The (frozen) settings record.
    table : dict
        The TOML table, as :func:`read_toml` gives it.
    source : str
        The file (or flag) named in the errors.
    name : str
        The table's name in the errors, ``campaign`` or ``plant.battery``.
    fixed : mapping, optional
        Fields the caller gives (passed to ``cls``); the table may not hold them.

    Raises
    ------
    SettingsError
        One line: ``SOURCE: [NAME] KEY: ...``.
    """
    if not isinstance(table, dict):
        raise SettingsError(f"{source}: [{name}]: expected a table, got {_describe(table)}")
    fixed = dict(fixed or {})
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        if key not in fields or key in fixed:
            raise SettingsError(f"{source}: [{name}] unknown key {key!r}")
        hint = hints.get(key)
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            kwargs[key] = settings_from_table(hint, value, source=source,
                                              name=f"{name}.{key}")
        else:
            kwargs[key] = _coerce(hint, value, f"[{name}] {key}", source)
    for key, field in fields.items():
        if (key not in kwargs and key not in fixed and field.default is dataclasses.MISSING
                and field.default_factory is dataclasses.MISSING):
            raise SettingsError(f"{source}: [{name}] missing key {key!r}")
    try:
        return cls(**kwargs, **fixed)
    except (ValueError, TypeError) as exc:
        raise SettingsError(f"{source}: [{name}] {_first_line(exc)}") from None


def load_settings(path: str | Path, cls: type[T], name: str, *,
                  only_table: bool = False) -> T:
    """``cls`` from table ``[name]`` of the file at ``path`` (the table must be there).

    Parameters
    ----------
    only_table : bool
        True: the file holds that table and nothing else (a file of one kind, such as
        ``tolerances.toml``). False: other tables are ignored (the ``[smpc]`` table of a
        ``campaign.toml`` serves ``scripts/design_smpc.py --settings``), but a key outside
        any table is an error.

    Raises
    ------
    SettingsError
        One line naming the file, the table and the key.
    """
    data = read_toml(path)
    for key, value in data.items():
        if key != name and (only_table or not isinstance(value, dict)):
            where = "table" if isinstance(value, dict) else "key outside any table"
            raise SettingsError(f"{path}: unknown {where} {key!r} (expected a [{name}] table)")
    if name not in data:
        raise SettingsError(f"{path}: missing table [{name}]")
    return settings_from_table(cls, data[name], source=str(path), name=name)


# ---------------------------------------------------------------------------- writing
def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a TOML basic string
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as TOML")


def table_to_toml(name: str, obj: Any, *, skip: tuple[str, ...] = ()) -> str:
    """``obj`` (a dataclass) as TOML: ``[name]`` with every field but ``skip``, then one
    ``[name.field]`` sub-table per nested dataclass (read back by
    :func:`settings_from_table`)."""
    hints = typing.get_type_hints(type(obj))
    lines, nested = [f"[{name}]"], []
    for field in dataclasses.fields(obj):
        if field.name in skip:
            continue
        value = getattr(obj, field.name)
        if dataclasses.is_dataclass(value):
            nested.append(table_to_toml(f"{name}.{field.name}", value))
            continue
        if hints.get(field.name) is float and isinstance(value, int) and not isinstance(
                value, bool):
            value = float(value)
        lines.append(f"{field.name} = {_value_text(value)}")
    return "\n".join(lines) + "\n" + "".join("\n" + text for text in nested)
