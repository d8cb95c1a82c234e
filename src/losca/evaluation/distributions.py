"""The distributions of encounter parameters: constant, uniform, truncated normal."""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import Field, model_validator

from ..spec import Positive, Spec

__all__ = ["Constant", "Distribution", "Normal", "Uniform"]


class Constant(Spec):
    """Every encounter the same ``value``."""

    kind: Literal["constant"]
    value: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.full(n, self.value)

    def bounds(self) -> tuple[float, float]:
        return self.value, self.value


class Uniform(Spec):
    """Uniform on [``low``, ``high``]."""

    kind: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _order(self) -> Uniform:
        if self.low > self.high:
            raise ValueError(f"uniform distribution needs low <= high (got {self.low:g} > {self.high:g})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, n)

    def bounds(self) -> tuple[float, float]:
        return self.low, self.high


class Normal(Spec):
    """Normal distribution truncated to [low, high]."""

    kind: Literal["normal"]
    mean: float
    std: Positive
    low: float = -math.inf
    high: float = math.inf
    model_config = Spec.model_config | {"allow_inf_nan": True}

    @model_validator(mode="after")
    def _order(self) -> Normal:
        if any(math.isnan(v) for v in (self.mean, self.std, self.low, self.high)) or not math.isfinite(self.mean):
            raise ValueError("normal distribution parameters must be numbers (mean finite)")
        if self.low >= self.high:
            raise ValueError(f"normal distribution needs low < high (got {self.low:g} >= {self.high:g})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        from scipy.stats import truncnorm  # only here: scipy.stats takes 0.8 s to import, and most specs draw no normal

        a, b = (self.low - self.mean) / self.std, (self.high - self.mean) / self.std
        return truncnorm.rvs(a, b, loc=self.mean, scale=self.std, size=n, random_state=rng)

    def bounds(self) -> tuple[float, float]:
        return self.low, self.high


Distribution = Annotated[Union[Constant, Uniform, Normal], Field(discriminator="kind")]
