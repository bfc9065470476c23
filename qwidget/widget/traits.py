"""The widget's trait types: every value a person or a cell may set is checked here.

Each type is a traitlets type (``Float``, ``Int``, ``Unicode``, ``Bool``) whose ``validate``
goes through :mod:`qwidget.engine.checks`, so a bad value gets the same sentence from a
trait, a constructor argument or the engine: ``alpha must be in (0, 1], got 1.5``. The error
is an :class:`InvalidValue`, which is both a ``ValueError`` (as everywhere in qwidget) and a
``traitlets.TraitError`` (as ipywidgets users expect): catch either.

Policy, after ipywidgets: what a person types is normalised where it is unambiguous (case and
spaces in a name, a float number of milliseconds rounded down), everything else is refused
with the value and what is allowed. Booleans are never numbers.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterable, Iterator, Mapping

from traitlets import Bool, Float, Instance, Int, TraitError, Unicode

from ..engine import checks
from ..engine.world import Rewards

__all__ = [
    "Choice",
    "Count",
    "Flag",
    "AtLeast",
    "InvalidValue",
    "Milliseconds",
    "RewardRules",
    "Seconds",
    "UnitInterval",
    "instance_of",
    "refusing",
]


class InvalidValue(TraitError, ValueError):
    """A value the widget refuses; the message names it and what is allowed.

    Examples
    --------
    >>> w.alpha = 1.5  # doctest: +SKIP
    Traceback (most recent call last):
    qwidget.widget.traits.InvalidValue: alpha must be in (0, 1], got 1.5
    """


@contextlib.contextmanager
def refusing() -> Iterator[None]:
    """Turn a ``ValueError`` raised inside into an :class:`InvalidValue` with its message."""
    try:
        yield
    except InvalidValue:
        raise
    except ValueError as error:
        raise InvalidValue(str(error)) from None


def instance_of(name: str, value: object, kind: type) -> object:
    """``value`` if it is a ``kind`` (a qwidget class); else an :class:`InvalidValue`."""
    if not isinstance(value, kind):
        raise InvalidValue(f"{name} must be a qwidget.{kind.__name__}, got {value!r}")
    return value


class UnitInterval(Float):
    """A float in ``[0, 1]``, or ``(0, 1]`` with ``open_left`` (a learning rate)."""

    def __init__(self, default: float, *, open_left: bool = False, **kwargs) -> None:
        super().__init__(default, **kwargs)
        self.open_left = open_left

    def validate(self, obj, value) -> float:
        with refusing():
            return checks.unit_interval(self.name, value, open_left=self.open_left)


class Milliseconds(Int):
    """A whole number of milliseconds in ``[0, maximum]``; a float is rounded down."""

    def __init__(self, default: int, *, maximum: int, **kwargs) -> None:
        super().__init__(default, **kwargs)
        self.maximum = maximum

    def validate(self, obj, value) -> int:
        with refusing():
            checked = checks.between(
                self.name, value, 0, self.maximum, unit="milliseconds per step"
            )
        return math.floor(checked)


def _spelling(name: str) -> str:
    return name.replace(" ", "").lower()


class Count(Int):
    """A whole number of at least ``minimum`` (0 or 1): n-step Sarsa's n, planning steps."""

    def __init__(self, default: int, *, minimum: int = 0, **kwargs) -> None:
        super().__init__(default, **kwargs)
        self.minimum = minimum

    def validate(self, obj, value) -> int:
        check = checks.positive_int if self.minimum >= 1 else checks.non_negative_int
        with refusing():
            return check(self.name, value)


class AtLeast(Float):
    """A finite float no smaller than ``minimum`` (Dyna-Q+'s κ)."""

    def __init__(self, default: float, *, minimum: float = 0.0, **kwargs) -> None:
        super().__init__(default, **kwargs)
        self.minimum = minimum

    def validate(self, obj, value) -> float:
        with refusing():
            return checks.at_least(self.name, value, self.minimum)


class Seconds(Float):
    """A duration of at least one second, or None for "never"."""

    def __init__(self, default: float | None, **kwargs) -> None:
        super().__init__(default, allow_none=True, **kwargs)

    def validate(self, obj, value) -> float:
        with refusing():
            return checks.at_least(self.name, value, 1)


class Choice(Unicode):
    """One name out of a few; case and spaces are ignored (``"frozen lake 4x4"``).

    Parameters
    ----------
    default : str
        The default name.
    names : callable
        ``names(owner)`` returns the allowed names, in the order the message lists them (a
        callable, so the list may depend on the widget, e.g. a "Custom" map).
    aliases : mapping, optional
        Other spellings and the name each stands for, e.g. the label shown in a dropdown.
    """

    def __init__(
        self,
        default: str,
        names: Callable[[object], Iterable[str]],
        aliases: Mapping[str, str] | None = None,
        **kwargs,
    ) -> None:
        super().__init__(default, **kwargs)
        self._names = names
        self._aliases = {_spelling(key): name for key, name in (aliases or {}).items()}

    def validate(self, obj, value) -> str:
        allowed = list(self._names(obj))
        if isinstance(value, str):
            spelled = _spelling(value)
            for name in allowed:
                if spelled == _spelling(name):
                    return name
            if self._aliases.get(spelled) in allowed:
                return self._aliases[spelled]
        with refusing():
            return checks.one_of(self.name, value, allowed)


class Flag(Bool):
    """traitlets' ``Bool`` (``True``/``False``, or 1/0), refusing with an :class:`InvalidValue`."""

    def error(self, obj, value, error=None, info=None):
        raise InvalidValue(f"{self.name} must be True or False, got {value!r}")


class RewardRules(Instance):
    """A :class:`~qwidget.engine.world.Rewards`; a dict of its fields is made into one.

    ``Rewards`` checks every number itself (finite, not too large), so NaN, inf and text are
    refused with its message, naming the field and the value.
    """

    def __init__(self, **kwargs) -> None:
        super().__init__(Rewards, args=(), **kwargs)

    def validate(self, obj, value) -> Rewards:
        if isinstance(value, Rewards):
            return value
        if isinstance(value, Mapping):
            with refusing():
                unknown = sorted(set(value) - set(Rewards.__dataclass_fields__), key=str)
                if unknown:
                    allowed = ", ".join(Rewards.__dataclass_fields__)
                    raise ValueError(f"unknown rewards {unknown}; allowed: {allowed}")
                return Rewards(**value)
        raise InvalidValue(
            f"{self.name} must be a qwidget.Rewards (e.g. qw.Rewards(step=-1, goal=10)) or a "
            f"dict of its fields, got {value!r}"
        )
