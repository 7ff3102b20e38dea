"""Validated configuration loading shared by every rsra-hil component.

All configuration is YAML. Every value is checked on load and a bad one raises
:class:`ConfigError` naming the offending field with its full dotted path
(``design.channels.q_dot``), so that a user can find it in the file.
"""
from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, TypeVar

import numpy as np
import yaml

T = TypeVar("T")

__all__ = [
    "ConfigError",
    "parse_yaml_file",
    "load_yaml",
    "deep_merge",
    "check_keys",
    "get_number",
    "get_int",
    "get_bool",
    "get_str",
    "get_choice",
    "get_matrix",
    "get_name_list",
    "get_number_list",
]


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range.

    Attributes
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"design.channels.q_dot"``.
    reason : str
        What is wrong with it.
    """

    def __init__(self, field: str, reason: str, source: str | None = None):
        self.field = field
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {reason}")


def load_yaml(path: str | Path) -> dict:
    """Read a YAML file that holds a mapping at top level.

    Parameters
    ----------
    path : str or Path
        The YAML file.

    Returns
    -------
    dict
        The parsed mapping; an empty file gives ``{}``.

    Raises
    ------
    ConfigError
        With field ``"<file>"``, if the file cannot be read, is not valid YAML, or its
        top level is not a mapping.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError("<file>", f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError("<file>", f"{path} is not valid YAML: {exc}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError("<file>", f"{path} must contain a mapping at top level")
    return data


def parse_yaml_file(path: str | Path, parse: Callable[[Any], T]) -> T:
    """``parse(load_yaml(path))``, with ``path`` named in any ConfigError that names no file.

    Parameters
    ----------
    path : str or Path
        The YAML file.
    parse : callable
        Validating parser of the loaded mapping.

    Returns
    -------
    T
        What ``parse`` returns.

    Raises
    ------
    ConfigError
        From :func:`load_yaml` or ``parse``; one without a ``source`` is re-raised with
        ``source=str(path)``.
    """
    try:
        return parse(load_yaml(path))
    except ConfigError as exc:
        if exc.source is None:
            raise ConfigError(exc.field, exc.reason, str(path)) from None
        raise


def deep_merge(base: Mapping, overlay: Mapping) -> dict:
    """Return ``base`` with ``overlay`` merged in.

    Nested mappings merge key by key; any other value of ``overlay`` replaces the value
    of ``base``. Neither input is modified (the result is a deep copy).

    Parameters
    ----------
    base : Mapping
        The defaults.
    overlay : Mapping
        The values that win.

    Returns
    -------
    dict
        The merged mapping.
    """
    out = copy.deepcopy(dict(base))
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def check_keys(data: object, allowed: Iterable[str], prefix: str = "") -> Mapping[str, Any]:
    """Refuse a non-mapping section and any key not in ``allowed``.

    Typos must not be silently ignored. Returns ``data`` so that
    ``sec = check_keys(sec, ...)`` types it as a mapping.

    Parameters
    ----------
    data : object
        The section to check.
    allowed : iterable of str
        The keys the section may hold.
    prefix : str
        Dotted path of the section, used to name it in errors.

    Returns
    -------
    Mapping
        ``data`` itself.

    Raises
    ------
    ConfigError
        If ``data`` is not a mapping (field ``prefix`` or ``"<root>"``), or on the first
        key not in ``allowed`` (field ``prefix.key``, the allowed keys listed).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(prefix or "<root>", f"expected a mapping, got {type(data).__name__}")
    names = set(allowed)
    for key in data:
        if key not in names:
            raise ConfigError(_join(prefix, str(key)),
                              f"unknown key (allowed: {', '.join(sorted(names))})")
    return data


_MISSING = object()


def _fetch(data: Mapping, key: str, prefix: str, default: Any):
    if key in data:
        return data[key]
    if default is _MISSING:
        raise ConfigError(_join(prefix, key), "missing")
    return default


def _as_float(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(field, f"expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return value


def get_number(data: Mapping, key: str, prefix: str = "", default: Any = _MISSING, *,
               minimum: float | None = None, maximum: float | None = None,
               exclusive_minimum: bool = False) -> float:
    """A finite float within optional bounds.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.
    minimum, maximum : float, optional
        Inclusive bounds.
    exclusive_minimum : bool
        Make ``minimum`` exclusive (value must be ``> minimum``).

    Returns
    -------
    float

    Raises
    ------
    ConfigError
        If the field is missing (and no default), is not an int or float (a bool is
        refused), is not finite, or lies outside the bounds.
    """
    field = _join(prefix, key)
    value = _as_float(_fetch(data, key, prefix, default), field)
    if minimum is not None:
        if exclusive_minimum and not value > minimum:
            raise ConfigError(field, f"must be > {minimum:g}, got {value:g}")
        if not exclusive_minimum and value < minimum:
            raise ConfigError(field, f"must be >= {minimum:g}, got {value:g}")
    if maximum is not None and value > maximum:
        raise ConfigError(field, f"must be <= {maximum:g}, got {value:g}")
    return value


def get_int(data: Mapping, key: str, prefix: str = "", default: Any = _MISSING, *,
            minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer within optional inclusive bounds.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.
    minimum, maximum : int, optional
        Inclusive bounds.

    Returns
    -------
    int

    Raises
    ------
    ConfigError
        If the field is missing (and no default), is not an ``int`` (a bool or a float
        such as ``2.0`` is refused), or lies outside the bounds.
    """
    field = _join(prefix, key)
    value = _fetch(data, key, prefix, default)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(field, f"expected an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ConfigError(field, f"must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ConfigError(field, f"must be <= {maximum}, got {value}")
    return value


def get_bool(data: Mapping, key: str, prefix: str = "", default: Any = _MISSING) -> bool:
    """A boolean.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.

    Returns
    -------
    bool

    Raises
    ------
    ConfigError
        If the field is missing (and no default) or is not ``true``/``false`` (0 and 1
        are refused).
    """
    field = _join(prefix, key)
    value = _fetch(data, key, prefix, default)
    if not isinstance(value, bool):
        raise ConfigError(field, f"expected true or false, got {value!r}")
    return value


def get_str(data: Mapping, key: str, prefix: str = "", default: Any = _MISSING) -> str:
    """A non-empty string.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.

    Returns
    -------
    str

    Raises
    ------
    ConfigError
        If the field is missing (and no default), is not a string, or is empty.
    """
    field = _join(prefix, key)
    value = _fetch(data, key, prefix, default)
    if not isinstance(value, str) or not value:
        raise ConfigError(field, f"expected a non-empty string, got {value!r}")
    return value


def get_choice(data: Mapping, key: str, choices: Iterable[str], prefix: str = "",
               default: Any = _MISSING) -> str:
    """A string that is one of ``choices``.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    choices : iterable of str
        The accepted values.
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.

    Returns
    -------
    str

    Raises
    ------
    ConfigError
        If the field is missing (and no default), is not a non-empty string, or is not
        one of ``choices``.
    """
    field = _join(prefix, key)
    value = get_str(data, key, prefix, default)
    choices = tuple(choices)
    if value not in choices:
        raise ConfigError(field, f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def get_number_list(data: Mapping, key: str, prefix: str = "", default: Any = _MISSING, *,
                    length: int | None = None, minimum: float | None = None) -> list[float]:
    """A list of finite floats, of optional fixed length and lower bound.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.
    length : int, optional
        Required number of entries.
    minimum : float, optional
        Inclusive lower bound of every entry.

    Returns
    -------
    list of float

    Raises
    ------
    ConfigError
        If the field is missing (and no default), is not a list or tuple, has the wrong
        length, or an entry (named ``field[i]``) is not a finite number or is below
        ``minimum``.
    """
    field = _join(prefix, key)
    value = _fetch(data, key, prefix, default)
    if not isinstance(value, (list, tuple)):
        raise ConfigError(field, f"expected a list of numbers, got {value!r}")
    if length is not None and len(value) != length:
        raise ConfigError(field, f"expected {length} entries, got {len(value)}")
    out = [_as_float(v, f"{field}[{i}]") for i, v in enumerate(value)]
    if minimum is not None:
        for i, v in enumerate(out):
            if v < minimum:
                raise ConfigError(f"{field}[{i}]", f"must be >= {minimum:g}, got {v:g}")
    return out


def get_name_list(data: Mapping, key: str, prefix: str = "", default: Any = _MISSING, *,
                  length: int | None = None, unique: bool = True) -> list[str]:
    """A list of non-empty strings, of optional fixed length, unique by default.

    Parameters
    ----------
    data : Mapping
        The section holding ``key``.
    key : str
    prefix : str
        Dotted path of ``data``, naming the field in errors.
    default : optional
        Used (and validated) when ``key`` is absent; without it the field is required.
    length : int, optional
        Required number of names.
    unique : bool
        Refuse repeated names.

    Returns
    -------
    list of str

    Raises
    ------
    ConfigError
        If the field is missing (and no default), is not a list or tuple of non-empty
        strings, has the wrong length, or (``unique``) repeats a name.
    """
    field = _join(prefix, key)
    value = _fetch(data, key, prefix, default)
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) and v for v in value):
        raise ConfigError(field, f"expected a list of names, got {value!r}")
    if length is not None and len(value) != length:
        raise ConfigError(field, f"expected {length} names, got {len(value)}")
    if unique and len(set(value)) != len(value):
        raise ConfigError(field, "names must be unique")
    return list(value)


def get_matrix(data: Mapping, key: str, shape: tuple[int, int], prefix: str = "") -> np.ndarray:
    """A numeric matrix of exactly ``shape``, given as a list of rows.

    Parameters
    ----------
    data : Mapping
        The configuration section holding the key.
    key : str
        Name of the field in ``data`` (required: there is no default).
    shape : tuple of int
        ``(rows, columns)``.
    prefix : str
        Dotted path of ``data`` in the file, used to name the field in errors.

    Returns
    -------
    ndarray, shape ``shape``, float

    Raises
    ------
    ConfigError
        If the field is missing, is not a list or tuple, has the wrong number of rows,
        or on the first row (``field[i]``) that is not a list of ``shape[1]`` entries or
        entry (``field[i][j]``) that is not a finite number.
    """
    field = _join(prefix, key)
    rows = _fetch(data, key, prefix, _MISSING)
    if not isinstance(rows, (list, tuple)):
        raise ConfigError(field, f"expected a list of {shape[0]} rows")
    if len(rows) != shape[0]:
        raise ConfigError(field, f"expected shape {shape[0]}x{shape[1]}: got {len(rows)} rows")
    out = np.empty(shape)
    for i, row in enumerate(rows):
        if not isinstance(row, (list, tuple)) or len(row) != shape[1]:
            n = len(row) if isinstance(row, (list, tuple)) else "not a list"
            raise ConfigError(f"{field}[{i}]",
                              f"expected shape {shape[0]}x{shape[1]}: row has {n} entries")
        for j, v in enumerate(row):
            out[i, j] = _as_float(v, f"{field}[{i}][{j}]")
    return out
