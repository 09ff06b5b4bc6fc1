"""Shared pydantic base for every scenario section: strict, no unknown keys, finite numbers."""

from __future__ import annotations

import functools
import re
import typing
from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator

#: What a scenario or sweep name may look like: it becomes part of a folder name under runs/.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")


def check_name(value: str) -> str:
    """``value`` if it is a plain name (letters, digits, '.', '_', '+', '-'; at most 100; no '..'), else ValueError."""
    if not NAME_PATTERN.fullmatch(value) or ".." in value:
        raise ValueError(
            f"{value[:60]!r} is not a plain name: use at most 100 letters, digits, '.', '_', '+' or '-', "
            "starting with a letter or digit (it names a folder under runs/, never a path)"
        )
    return value


@functools.lru_cache(maxsize=None)
def _admits_bool(annotation: Any) -> bool:
    if annotation is bool or annotation is Any:
        return True
    if annotation is type(None):
        return False
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _admits_bool(typing.get_args(annotation)[0])
    if origin is typing.Literal:
        return any(isinstance(a, bool) for a in typing.get_args(annotation))
    if origin is typing.Union or type(annotation).__name__ == "UnionType":
        return any(_admits_bool(a) for a in typing.get_args(annotation))
    return not (annotation in (int, float) or origin in (list, tuple, dict))


class Section(BaseModel):
    """A scenario section. Unknown keys are errors; values are validated on assignment too.

    Numbers are finite (``.inf`` and ``.nan`` are refused everywhere; where "no limit" means something a
    field takes ``null``), and ``true``/``false`` is not a number.
    """

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_bool_numbers(cls, data: Any) -> Any:
        # A boolean where a number belongs is handed on as its YAML spelling, which the number
        # validator then refuses at the field's own location ("robots.count: ... not a number").
        if isinstance(data, dict) and any(isinstance(v, bool) for v in data.values()):
            fields = cls.model_fields
            data = {
                k: (str(v).lower() if isinstance(v, bool) and k in fields and not _admits_bool(fields[k].annotation) else v)
                for k, v in data.items()
            }
        return data
