"""The one list of units a scenario file may use, and the parser for quantity strings.

A quantity is written as a string with a unit, ``"300000 ft"``, ``"7.292e-5 rad/s"``
(docs/scenario-format.md, "Quantities"). :data:`UNITS` maps each dimension to the units
accepted for it and the factor that converts a value in that unit to the internal unit (the
first unit listed for the dimension: ft, ft/s, ft/s^2, rad, rad/s, s, Hz, psf, ft^3/s^2, slug,
slug*ft^2, ft^2, BTU/ft^2/s, lb).

Exact definitions used: 1 ft = 0.3048 m, 1 nmi = 1852 m, 1 kt = 1852/3600 m/s,
1 slug = 14.59390293720636 kg, 1 psf = 1 lbf/ft^2 = 47.88025898033584 Pa,
1 lbf = 4.4482216152605 N.
"""
from __future__ import annotations

import math
import re

__all__ = [
    "UNITS",
    "INTERNAL_UNIT",
    "EXAMPLES",
    "QuantityError",
    "parse_quantity",
    "from_internal",
    "describe_units",
    "quantity_dimension_unit",
]

_M_PER_FT = 0.3048
_KG_PER_SLUG = 14.59390293720636
_PA_PER_PSF = 47.88025898033584
_N_PER_LBF = 4.4482216152605

# dimension -> {unit: factor to the internal unit}; the first unit of each is the internal one.
UNITS: dict[str, dict[str, float]] = {
    "length": {
        "ft": 1.0,
        "m": 1.0 / _M_PER_FT,
        "km": 1000.0 / _M_PER_FT,
        "nmi": 1852.0 / _M_PER_FT,
    },
    "speed": {
        "ft/s": 1.0,
        "m/s": 1.0 / _M_PER_FT,
        "kt": 1852.0 / 3600.0 / _M_PER_FT,
    },
    "acceleration": {
        "ft/s^2": 1.0,
        "m/s^2": 1.0 / _M_PER_FT,
        "g": 9.80665 / _M_PER_FT,          # standard gravity (a burn's "1 g")
    },
    "angle": {
        "rad": 1.0,
        "deg": math.pi / 180.0,
    },
    "angular_rate": {
        "rad/s": 1.0,
        "deg/s": math.pi / 180.0,
    },
    "time": {
        "s": 1.0,
        "min": 60.0,
    },
    "frequency": {
        "Hz": 1.0,
    },
    "pressure": {
        "psf": 1.0,
        "lbf/ft^2": 1.0,
        "Pa": 1.0 / _PA_PER_PSF,
    },
    "gravitational_parameter": {
        "ft^3/s^2": 1.0,
        "m^3/s^2": 1.0 / _M_PER_FT**3,
    },
    "mass": {
        "slug": 1.0,
        "kg": 1.0 / _KG_PER_SLUG,
    },
    "moment_of_inertia": {
        "slug*ft^2": 1.0,
        "kg*m^2": 1.0 / (_KG_PER_SLUG * _M_PER_FT**2),
    },
    "area": {
        "ft^2": 1.0,
        "m^2": 1.0 / _M_PER_FT**2,
    },
    "heat_flux": {
        "BTU/ft^2/s": 1.0,
    },
    "force": {          # the thesis's weights and thrusts (W = m g0, Martinsen 1968)
        "lb": 1.0,
        "lbf": 1.0,
        "N": 1.0 / _N_PER_LBF,
    },
}

INTERNAL_UNIT: dict[str, str] = {dim: next(iter(units)) for dim, units in UNITS.items()}

# The order in which error messages list the units (the user-facing order of the doc table).
_LISTING: dict[str, tuple[str, ...]] = {
    "angle": ("deg", "rad"),
    "angular_rate": ("deg/s", "rad/s"),
}

# An example for each dimension, shown in error messages.
EXAMPLES: dict[str, str] = {
    "length": "300000 ft",
    "speed": "24000 ft/s",
    "acceleration": "32.17 ft/s^2",
    "angle": "15 deg",
    "angular_rate": "5 deg/s",
    "time": "185 s",
    "frequency": "100 Hz",
    "pressure": "23.6 psf",
    "gravitational_parameter": "1.40765e16 ft^3/s^2",
    "mass": "242 slug",
    "moment_of_inertia": "10000 slug*ft^2",
    "area": "330 ft^2",
    "heat_flux": "200 BTU/ft^2/s",
    "force": "100000 lb",
}

_DIMENSION_WORDS: dict[str, str] = {
    "length": "length",
    "speed": "speed",
    "acceleration": "acceleration",
    "angle": "angle",
    "angular_rate": "angular rate",
    "time": "time",
    "frequency": "frequency",
    "pressure": "pressure",
    "gravitational_parameter": "gravitational parameter",
    "mass": "mass",
    "moment_of_inertia": "moment of inertia",
    "area": "area",
    "heat_flux": "heat flux",
    "force": "force",
}

_UNIT_TO_DIMENSION: dict[str, str] = {
    unit: dim for dim, units in UNITS.items() for unit in units
}

# A number (decimal or scientific notation, or a spelled-out nan/inf so that it can be
# reported as "not finite"), optional spaces, then the unit.
_QUANTITY_RE = re.compile(
    r"""^\s*
    (?P<number>[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?))
    \s*(?P<unit>.*?)\s*$""",
    re.VERBOSE | re.IGNORECASE | re.DOTALL,
)

_MAX_SHOWN = 60


class QuantityError(ValueError):
    """A value that is not a valid quantity string of the expected dimension.

    ``str()`` is ``expected <expected>, got <got>``, e.g.
    ``expected a quantity in ft, m, km or nmi (e.g. "300000 ft"), got "high"``.
    """

    def __init__(self, expected: str, got: str):
        super().__init__(expected, got)
        self.expected = expected
        self.got = got

    def __str__(self) -> str:
        return f"expected {self.expected}, got {self.got}"


def _dimension_key(dimension: str) -> str:
    key = dimension.strip().replace(" ", "_").replace("-", "_")
    if key not in UNITS:
        raise KeyError(f"unknown dimension {dimension!r}; known: {', '.join(UNITS)}")
    return key


def describe_units(dimension: str) -> str:
    """``"ft, m, km or nmi"``: the accepted units of a dimension, for messages."""
    dim = _dimension_key(dimension)
    units = list(_LISTING.get(dim, tuple(UNITS[dim])))
    if len(units) == 1:
        return units[0]
    return ", ".join(units[:-1]) + " or " + units[-1]


def _expected(dim: str) -> str:
    return f'a quantity in {describe_units(dim)} (e.g. "{EXAMPLES[dim]}")'


def _show(text: str) -> str:
    """A string as it appears in a message: quoted, on one line, shortened if long."""
    shown = text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."
    out = []
    for ch in shown:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch.isprintable():
            out.append(ch)
        else:
            out.append(ch.encode("unicode_escape", "backslashreplace").decode("ascii"))
    return '"' + "".join(out) + '"'


def _show_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "an array"
    if value is None:
        return "nothing"
    return f"a {type(value).__name__}"


def parse_quantity(text: object, dimension: str) -> float:
    """Parse ``"<number> <unit>"`` of the given dimension into the internal unit.

    ``dimension`` is a key of :data:`UNITS` (``"length"``, ``"angle"``, ``"angular_rate"``...;
    a space instead of the underscore is accepted). Raises :class:`QuantityError` for anything
    that is not such a string: bare numbers, ``{value=..., unit=...}`` tables, NaN or infinite
    numbers, unknown units and units of another dimension. An unknown ``dimension`` is a
    programming error and raises ``KeyError``.
    """
    dim = _dimension_key(dimension)
    # the message is worked out only for a bad value: a scenario build parses dozens of
    # quantities (and a Monte Carlo worker builds a scenario a run)
    example = EXAMPLES[dim]
    if not isinstance(text, str):
        if isinstance(text, bool):
            raise QuantityError(_expected(dim), _show_value(text))
        if isinstance(text, (int, float)):
            raise QuantityError(
                _expected(dim),
                f'{_show_value(text)} (a bare number; write it with a unit as a string, '
                f'e.g. "{example}")',
            )
        if isinstance(text, dict):
            raise QuantityError(
                _expected(dim),
                f'a table; write a string like "{example}" instead of '
                "{ value = ..., unit = ... }",
            )
        raise QuantityError(_expected(dim), _show_value(text))

    m = _QUANTITY_RE.match(text)
    if m is None:
        raise QuantityError(_expected(dim), _show(text))
    number_text, unit = m.group("number"), m.group("unit")
    unit = re.sub(r"\s+", "", unit)
    try:
        number = float(number_text)
    except ValueError:  # pragma: no cover - the pattern only admits float() syntax
        raise QuantityError(_expected(dim), _show(text)) from None
    if not math.isfinite(number):
        raise QuantityError(_expected(dim), f"{_show(text)} (not a finite number)")
    if not unit:
        raise QuantityError(_expected(dim), f"{_show(text)} (no unit)")
    units = UNITS[dim]
    factor = units.get(unit)
    if factor is None:
        other = _UNIT_TO_DIMENSION.get(unit)
        if other is not None:
            raise QuantityError(
                _expected(dim),
                f"{_show(text)} ({unit} is a unit of {_DIMENSION_WORDS[other]}, "
                f"not of {_DIMENSION_WORDS[dim]})",
            )
        folded = [u for u in units if u.lower() == unit.lower()]
        hint = f'; did you mean "{folded[0]}"?' if folded else ""
        raise QuantityError(_expected(dim), f"{_show(text)} (unknown unit {_show(unit)}{hint})")
    value = number * factor
    if not math.isfinite(value):
        raise QuantityError(_expected(dim), f"{_show(text)} (too large)")
    return value


def from_internal(value: float, dimension: str, unit: str) -> float:
    """Convert a value in the internal unit of ``dimension`` to ``unit``."""
    dim = _dimension_key(dimension)
    return value / UNITS[dim][unit]


def quantity_dimension_unit(text: str) -> tuple[str, str] | None:
    """(dimension, unit) of a valid quantity string such as ``"-1 deg"`` (``("angle",
    "deg")``), or None when `text` is not one (a Monte Carlo dispersion takes its units from
    the scenario value it disperses)."""
    if not isinstance(text, str):
        return None
    m = _QUANTITY_RE.match(text)
    if m is None:
        return None
    unit = re.sub(r"\s+", "", m.group("unit"))
    dim = _UNIT_TO_DIMENSION.get(unit)
    if dim is None:
        return None
    try:
        parse_quantity(text, dim)
    except QuantityError:
        return None
    return dim, unit
