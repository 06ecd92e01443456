"""Building blocks of the configuration models: strict value types and tables whose errors are ConfigErrors.

Both plants' configurations and the runners' settings tables are built from these:

- :data:`Real`, :data:`Integer` and :data:`Flag` are numbers and booleans that do not stand in
  for each other: TOML ``true`` is not the number 1, ``1`` is not a boolean, and a string is
  neither (``--set plant.m=true`` is an error naming ``plant.m``).
- :class:`ConfigTable` forbids unknown keys and checks every assignment
  (``cfg.plant.m = -1`` raises :class:`~iicontrol.errors.ConfigError` naming ``plant.m``; an
  unknown attribute raises :class:`~iicontrol.errors.UnknownNameError` with the closest key).
  :func:`name_tables` gives every table of a configuration its dotted path for these messages.
"""

from __future__ import annotations

import operator
import types
import typing
from typing import Annotated, Any, ClassVar

from pydantic import BaseModel, BeforeValidator, ConfigDict, Strict, ValidationError

from .errors import ConfigError, UnknownNameError, did_you_mean
from .overrides import format_validation_error, table_keys


def reject_bool(value: Any) -> Any:
    """Before-validator of a number: a boolean is an error, anything else passes on."""
    if isinstance(value, bool):
        raise ValueError("must be a number, not a boolean")
    return value


def _integer(value: Any) -> Any:
    """Before-validator of an integer: no booleans; integral floats and integer-like objects become ``int``."""
    if isinstance(value, bool):
        raise ValueError("must be an integer, not a boolean")
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if not isinstance(value, (int, float, str)) and hasattr(value, "__index__"):
        return operator.index(value)  # numpy integers
    return value


Real = Annotated[float, BeforeValidator(reject_bool), Strict()]
"""A real number (an int is accepted); booleans and strings are errors."""
Integer = Annotated[int, BeforeValidator(_integer), Strict()]
"""An integer (an integral float is accepted); booleans, fractions and strings are errors."""
Flag = Annotated[bool, Strict()]
"""A boolean: ``true`` or ``false`` only (not 0, 1 or ``"yes"``)."""


class ConfigTable(BaseModel):
    """A table of a configuration: unknown keys are errors and every assignment is validated.

    Attributes:
        table_name: Dotted path of the table in its configuration (``"plant"``; ``""`` for the
            root), set by :func:`name_tables`, used in messages.

    """

    model_config = ConfigDict(extra="forbid", validate_assignment=True)
    table_name: ClassVar[str] = ""

    def __setattr__(self, name: str, value: Any) -> None:
        """Assign a field, raising ConfigError (not pydantic's error) for an unknown key or a bad value."""
        cls = type(self)
        base = f"{cls.table_name}." if cls.table_name else ""
        if name not in cls.model_fields and not name.startswith("_"):
            keys = table_keys(cls)
            where = f"[{cls.table_name}]" if cls.table_name else "the configuration"
            raise UnknownNameError(
                f"{base}{name}: unknown key (allowed keys of {where}: {', '.join(keys)})"
                + did_you_mean(name, keys, prefix=base)
            )
        if cls.model_config.get("frozen"):
            raise ConfigError(
                f"{base}{name}: cannot assign {value!r:.60}: this configuration is immutable; "
                f"build a new one with the override {base}{name}"
            )
        try:
            super().__setattr__(name, value)
        except ValidationError as exc:
            raise config_error(exc, prefix=base, model=cls) from None


def config_error(exc: ValidationError, prefix: str = "", model: type[BaseModel] | None = None) -> ConfigError:
    """Build the one-line error of a pydantic error: UnknownNameError for an unknown key, else ConfigError.

    Args:
        exc: The pydantic error.
        prefix: Dotted path of the validated data in the configuration (``"uncertain."``).
        model: The model that raised it (for the allowed keys and the closest one).

    """
    unknown = any(err["type"] == "extra_forbidden" for err in exc.errors())
    return (UnknownNameError if unknown else ConfigError)(format_validation_error(exc, prefix=prefix, model=model))


def name_tables(root: type[BaseModel], prefix: str = "") -> None:
    """Set :attr:`ConfigTable.table_name` of every table below ``root`` to its dotted path.

    A table inside a mapping (``uncertainty.<parameter>``) is named with ``<key>`` for the key;
    every member of a tagged union (the drilling ``[inner]``) gets the union's path.

    Args:
        root: The configuration model.
        prefix: Dotted path of ``root`` (``""`` for a whole configuration).

    """
    for name, field in root.model_fields.items():
        path = f"{prefix}.{field.alias or name}" if prefix else field.alias or name
        for model, where in _tables_in(field.annotation, path):
            model.table_name = where
            name_tables(model, where)


def _tables_in(annotation: Any, path: str) -> list[tuple[type[ConfigTable], str]]:
    """Every table model in a field's type, with its dotted path."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is Annotated:
        return _tables_in(args[0], path)
    if isinstance(annotation, type) and issubclass(annotation, ConfigTable):
        return [(annotation, path)]
    if origin is dict:
        return _tables_in(args[1], f"{path}.<key>")
    if origin in (typing.Union, types.UnionType):
        return [table for arg in args for table in _tables_in(arg, path)]
    return []
