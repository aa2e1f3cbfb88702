"""One check per kind of setting, one wording for every bad one.

Each function raises ``ValueError("<owner> <name> must be <what>, got <value>")``: the owner (``QP
setting``, ``plan setting``, ``push``; empty for a bare name), the setting's name and the bad value, so
a bad setting reads the same wherever it enters::

    QP setting icp_gain must be a finite number >= 0, got -1.0
    push sigma must be a finite number in (0, 1] s (a push, not a lean), got 2.0
    MPC setting cold_iterations must be an integer >= 1, got 0
    simulation contact must be one of fixed, foot, got 'ice'

Booleans are refused where a number or an integer is asked for (``True`` is no gain).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable
from dataclasses import fields


def _named(owner: str, name: str) -> str:
    return f"{owner} {name}" if owner else name


def _shown(value) -> str:
    """A number as printed (``0.0``, ``nan``, also for NumPy scalars), anything else as its repr."""
    return str(value) if isinstance(value, numbers.Number) else repr(value)


def _bounds(minimum, maximum, strict_minimum: bool, strict_maximum: bool, unit: str, why: str) -> str:
    if minimum is not None and maximum is not None:
        text = f" in {'(' if strict_minimum else '['}{minimum:g}, {maximum:g}{')' if strict_maximum else ']'}"
    elif minimum is not None:
        text = f" {'>' if strict_minimum else '>='} {minimum:g}"
    elif maximum is not None:
        text = f" {'<' if strict_maximum else '<='} {maximum:g}"
    else:
        text = ""
    return text + (f" {unit}" if unit and text else "") + (f" ({why})" if why else "")


def _within(value, minimum, maximum, strict_minimum: bool, strict_maximum: bool) -> bool:
    if minimum is not None and not (value > minimum if strict_minimum else value >= minimum):
        return False
    return maximum is None or (value < maximum if strict_maximum else value <= maximum)


def check_number(
    owner: str,
    name: str,
    value,
    minimum: float | None = None,
    maximum: float | None = None,
    *,
    strict_minimum: bool = False,
    strict_maximum: bool = False,
    unit: str = "",
    why: str = "",
) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite real number (not a bool) within the bounds.

    ``strict_minimum``/``strict_maximum`` exclude the bound itself; ``unit`` (shown after a bound) and
    ``why`` (the reason for a bound, or what the number means) only enter the message.
    """
    real = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    if not (real and _within(value, minimum, maximum, strict_minimum, strict_maximum)):
        what = _bounds(minimum, maximum, strict_minimum, strict_maximum, unit, why)
        raise ValueError(f"{_named(owner, name)} must be a finite number{what}, got {_shown(value)}")


def check_numbers(owner: str, names: Iterable[str], source, minimum: float | None = None, **options) -> None:
    """:func:`check_number` on each attribute ``names`` of ``source`` (a dataclass's fields)."""
    for name in names:
        check_number(owner, name, getattr(source, name), minimum, **options)


def check_fields(
    owner: str,
    source,
    minimum: float | None = None,
    *,
    integers: Iterable[str] = (),
    optional: Iterable[str] = (),
    skip: Iterable[str] = (),
    **options,
) -> None:
    """:func:`check_number` on every field of the dataclass ``source``, in their order, with ``minimum``
    and ``options``: :func:`check_integer` (with ``minimum``) on those of ``integers``; those of
    ``optional`` may also be None; those of ``skip`` are left to the caller."""
    integers, optional, skip = set(integers), set(optional), set(skip)
    for item in fields(source):
        value = getattr(source, item.name)
        if item.name in skip or (value is None and item.name in optional):
            continue
        if item.name in integers:
            check_integer(owner, item.name, value, minimum)
        else:
            check_number(owner, item.name, value, minimum, **options)


def fields_checked(owner: str, minimum: float | None = None, **options) -> Callable[[type], type]:
    """Class decorator, under ``@dataclass``: the class's ``__post_init__`` is :func:`check_fields` with
    these arguments, so a dataclass of numbers states its bounds once, at its head::

        @dataclass(frozen=True)
        @fields_checked("contact", 0, strict_minimum=True)
        class ContactParameters: ...
    """

    def decorate(cls: type) -> type:
        if "__dataclass_fields__" in vars(cls):  # @dataclass ran first: it would never call the check
            raise TypeError(f"@fields_checked goes under @dataclass, not above it ({cls.__name__})")

        def __post_init__(self) -> None:  # noqa: N807 - the dataclass hook's own name
            check_fields(owner, self, minimum, **options)

        cls.__post_init__ = __post_init__
        return cls

    return decorate


def check_integer(
    owner: str, name: str, value, minimum: int | None = None, maximum: int | None = None, *, why: str = ""
) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer (not a bool) in [``minimum``, ``maximum``]."""
    integer = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if not (integer and _within(value, minimum, maximum, False, False)):
        what = _bounds(minimum, maximum, False, False, "", why)
        raise ValueError(f"{_named(owner, name)} must be an integer{what}, got {_shown(value)}")


def check_choice(owner: str, name: str, value, choices: Iterable) -> None:
    """Raise ``ValueError`` unless ``value`` is one of ``choices``."""
    choices = tuple(choices)
    if value not in choices:
        raise ValueError(f"{_named(owner, name)} must be one of {', '.join(map(str, choices))}, got {value!r}")
