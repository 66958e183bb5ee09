"""The base of every validated configuration: strict, immutable pydantic models."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StrictModel(BaseModel):
    """Unknown keys, NaN and infinities are errors; validated configs are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
