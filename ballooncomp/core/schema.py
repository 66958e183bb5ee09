"""The base of every validated configuration: strict, immutable pydantic models.

Strict: a boolean is not a number (``vertical_speed: true`` is an error, not 1.0), a count is an
integer (2.5 is not 2), a string is not a number. Integers are numbers where a float is asked.
YAML and JSON have no tuples, so a tuple field takes a list when declared
``Annotated[tuple[...], LISTS]`` (its items stay strict), as ``ballooncomp.task.Point`` is.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Strict

#: mark a tuple type so that a list (all YAML and JSON give) is taken for it
LISTS = Strict(False)


class StrictModel(BaseModel):
    """Unknown keys, NaN and infinities are errors; validated configs are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)
