"""Sounding readers: the University of Wyoming text list and a plain CSV, both → :class:`Profile`.
Each parses a file's text; :func:`ballooncomp.weather.formats.read_sounding` reads a file in the
format its suffix (or the scenario's ``format:``) names.

**Wyoming text list** (what weather.uwyo.edu prints for "Text: List"): a header row of column
names (PRES HGHT TEMP DWPT … DRCT SKNT …), a units row, dashed rules, then one row per level in
fixed-width columns of seven characters. A blank field is a missing value. Rows without a height
or without a wind (DRCT and SKNT) are skipped, and so are rows below the ground: below the
``Station elevation`` the file states, or, when it states none, below the first row with a
temperature (the surface observation). HGHT is metres above mean sea level, DRCT the direction
the wind comes *from* (degrees clockwise from north), SKNT knots, TEMP °C (the air's, which a
thermal balloon flies in). The table ends at the first
line that is not a row of numbers when no row of numbers follows it (the station information,
an HTML page's tail); a line that is not one *between* rows (a typo) is refused, naming it.

**CSV**: a header row and one row per level, ``#`` starting a comment line. Columns
``height_m, direction_deg, speed_ms`` (direction the wind comes from, m/s; ``speed_kt`` for
knots) or ``height_m, u_ms, v_ms`` (towards east and north), and optionally ``temperature_c``
(the air's, which a thermal balloon flies in). Heights are metres above mean sea
level; the first level is taken as the ground. A row with an empty field is skipped.

Every value used is checked against :mod:`ballooncomp.weather.limits` (finite, a speed at most
150 m/s, a direction in [0, 360], a height in [-2,000, 100,000] m); the first value outside is
refused naming the file, the line and the value. No error quotes a line of the file.
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np

from ballooncomp.core.errors import ConfigError
from ballooncomp.weather.limits import (
    DIRECTION_DEG,
    GROUND_M,
    HEIGHT_M,
    SPEED_KT,
    SPEED_MS,
    TEMPERATURE_C,
)
from ballooncomp.weather.profile import Profile, from_direction
from ballooncomp.world.site import KNOT

WIDTH = 7  # characters per column of a Wyoming text list
_ELEVATION = re.compile(r"Station elevation:\s*(-?\d+(?:\.\d*)?)")
#: most levels a sounding may have (a radiosonde ascent has a few hundred)
MAX_LEVELS = 20_000


def _levels(
    rows: list[tuple[int, float, float, float, float]], label: str, what: str
) -> tuple[np.ndarray, ...]:
    """Height, u, v and temperature (°C, NaN where none) from (line, height, u, v, temperature)
    rows in file order; heights must increase."""
    if not rows:
        raise ConfigError([f"{label}: no level with a height and a wind; is this {what}?"])
    if len(rows) > MAX_LEVELS:
        raise ConfigError([f"{label}: {len(rows):,} levels, more than {MAX_LEVELS:,}"])
    kept = [rows[0]]
    for row in rows[1:]:
        if row[1] == kept[-1][1]:
            continue  # a repeated height (a significant level listed twice): the first wins
        if row[1] < kept[-1][1]:
            raise ConfigError(
                [
                    f"{label} line {row[0]}: height {row[1]:g} m is below the previous level's "
                    f"{kept[-1][1]:g} m; a sounding's heights must increase upwards"
                ]
            )
        kept.append(row)
    _, height, u, v, temperature = (np.array(column) for column in zip(*kept, strict=True))
    return height, u, v, temperature.astype(float)


def _fields(line: str, count: int) -> tuple[list[float | None], int | None]:
    """A Wyoming row's ``count`` fixed-width values (None where blank), and the index of the
    first field that is not a number (None when all are)."""
    values: list[float | None] = []
    for index in range(count):
        field = line[WIDTH * index : WIDTH * (index + 1)].strip()
        try:
            values.append(float(field) if field else None)
        except ValueError:
            return values, index
    return values, None


def _skipped(line: str) -> bool:
    """A blank line, a dashed rule or the units row: neither a row nor the table's end."""
    return not line.strip() or set(line.strip()) <= {"-"} or line.split()[0] == "hPa"


def _is_header(line: str) -> bool:
    return "HGHT" in line.split() and "PRES" in line.split()


def _rows_follow(lines: list[str], count: int) -> bool:
    """Whether a row of numbers comes among ``lines`` before another sounding's header: then
    the line before them that is not a row is a typo, not the table's end."""
    for line in lines:
        if _is_header(line):
            return False
        if not _skipped(line) and _fields(line, count)[1] is None:
            return True
    return False


def read_wyoming(text: str, label: str = "sounding") -> Profile:
    """Parse a University of Wyoming text list (see the module's docstring)."""
    lines = text.splitlines()
    header = next((n for n, line in enumerate(lines) if _is_header(line)), None)
    if header is None:
        raise ConfigError(
            [
                f"{label}: no header row with PRES and HGHT; give a University of Wyoming text "
                "list, or a CSV file (format: csv)"
            ]
        )
    names = lines[header].split()
    missing = [name for name in ("HGHT", "DRCT", "SKNT") if name not in names]
    if missing:
        raise ConfigError([f"{label} line {header + 1}: no {', '.join(missing)} column"])
    column = {name: names.index(name) for name in names}
    ground = None
    elevation = _ELEVATION.search(text)
    if elevation:
        line = text.count("\n", 0, elevation.start()) + 1
        where = f"{label} line {line}: Station elevation"
        ground = GROUND_M.check(float(elevation.group(1)), where, "correct the line")
    rows: list[tuple[int, float, float, float, float | None]] = []
    numbers = False  # whether a row of numbers has been read
    for index in range(header + 1, len(lines)):
        line, number = lines[index], index + 1
        if _skipped(line):
            continue
        values, bad = _fields(line, len(names))
        if bad is not None:
            if numbers and not _rows_follow(lines[index + 1 :], len(names)):
                break  # the table has ended (station information, HTML)
            first = WIDTH * bad + 1
            raise ConfigError(
                [
                    f"{label} line {number}: its {names[bad]} field (characters {first}–"
                    f"{first + WIDTH - 1}) is not a number, so it is not a row of numbers; "
                    "correct it (the columns are 7 characters wide, a blank field is missing)"
                ]
            )
        numbers = True
        where = f"{label} line {number}:"
        height = values[column["HGHT"]]
        direction, knots = values[column["DRCT"]], values[column["SKNT"]]
        temperature = values[column["TEMP"]] if "TEMP" in column else None
        if height is None:
            continue
        HEIGHT_M.check(height, f"{where} HGHT", "correct the line")
        if temperature is not None:
            TEMPERATURE_C.check(temperature, f"{where} TEMP", "correct the line")
        if ground is None and temperature is not None:
            ground = height  # the surface observation: the first row with a temperature
        if direction is None or knots is None:
            continue  # no wind at this level
        DIRECTION_DEG.check(direction, f"{where} DRCT", "correct the line")
        SPEED_KT.check(knots, f"{where} SKNT", "correct the line")
        rows.append((number, height, direction, knots * KNOT, temperature))
    surface = ground if ground is not None else (rows[0][1] if rows else 0.0)
    above = [
        (number, height, *from_direction(direction, speed), np.nan if air is None else air)
        for number, height, direction, speed, air in rows
        if height >= surface
    ]
    height, u, v, air = _levels(above, label, "a Wyoming text list")
    return Profile(height, u.astype(float), v.astype(float), surface, Path(label).name, air)


def read_csv(text: str, label: str = "sounding") -> Profile:
    """Parse a CSV sounding (see the module's docstring)."""
    # comment lines blanked, not dropped: the reader's line numbers stay the file's
    lines = ["" if line.lstrip().startswith("#") else line for line in text.splitlines()]
    reader = csv.reader(io.StringIO("\n".join(lines)))
    header = [name.strip() for name in next((row for row in reader if row), [])]
    forms = {  # the columns, and the speed's limit and factor to m/s
        ("height_m", "direction_deg", "speed_ms"): (SPEED_MS, 1.0),
        ("height_m", "direction_deg", "speed_kt"): (SPEED_KT, KNOT),
        ("height_m", "u_ms", "v_ms"): None,
    }
    form = next((names for names in forms if set(names) <= set(header)), None)
    if form is None:
        raise ConfigError(
            [
                f"{label}{f' line {reader.line_num}' if header else ''}: the header lacks "
                "the columns; give height_m,direction_deg,speed_ms (or speed_kt) or "
                "height_m,u_ms,v_ms"
            ]
        )
    index = [header.index(name) for name in form]
    air_column = header.index("temperature_c") if "temperature_c" in header else None
    rows = []
    for row in reader:
        where = f"{label} line {reader.line_num}:"
        cells = [row[i].strip() if i < len(row) else "" for i in index]
        if not all(cells):
            continue  # a blank line, or a missing value: no level here
        values = []
        for name, cell in zip(form, cells, strict=True):
            try:
                values.append(float(cell))
            except ValueError:
                raise ConfigError([f"{where} {name} is not a number; correct it"]) from None
        height, first, second = values
        HEIGHT_M.check(height, f"{where} height_m", "correct the line")
        air = _air_temperature(row, air_column, where)
        if forms[form] is None:
            speed = float(np.hypot(first, second))
            if not SPEED_MS.holds(speed):
                raise ConfigError(
                    [
                        f"{where} u_ms {first:g}, v_ms {second:g}: a wind of {speed:g} m/s "
                        f"{SPEED_MS.outside()}; correct the line"
                    ]
                )
            rows.append((reader.line_num, height, first, second, air))
        else:
            limit, factor = forms[form]
            DIRECTION_DEG.check(first, f"{where} direction_deg", "correct the line")
            limit.check(second, f"{where} {form[2]}", "correct the line")
            rows.append((reader.line_num, height, *from_direction(first, second * factor), air))
    height, u, v, air = _levels(rows, label, "a CSV sounding")
    return Profile(
        height,
        u.astype(float),
        v.astype(float),
        float(height[0]),
        Path(label).name,
        air if air_column is not None else None,
    )


def _air_temperature(row: list[str], column: int | None, where: str) -> float:
    """A CSV row's ``temperature_c`` (NaN where there is no such column or the cell is empty)."""
    cell = row[column].strip() if column is not None and column < len(row) else ""
    if not cell:
        return np.nan
    try:
        value = float(cell)
    except ValueError:
        raise ConfigError([f"{where} temperature_c is not a number; correct it"]) from None
    return TEMPERATURE_C.check(value, f"{where} temperature_c", "correct the line")
