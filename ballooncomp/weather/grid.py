"""Model grids: u and v over time, levels, latitude and longitude, from NetCDF through xarray.

The layouts of ERA5 and GFS files as distributed are recognised by their names (ERA5: ``u``,
``v``, ``z`` on ``pressure_level`` × ``latitude`` × ``longitude`` × ``valid_time``, ensemble
members along ``number``; GFS: ``ugrd``/``u-component_of_wind_isobaric`` … on ``isobaric`` or
``lev``, ``lat``, ``lon``, ``time``); other names can be given. Levels are pressure (hPa or Pa,
heights from the geopotential ``z`` / 9.80665 or the geopotential height ``gh``, else the ICAO
standard atmosphere) or heights in metres (``height``, ``heightAboveGround``, ``altitude``).

xarray (and a NetCDF engine, and scipy for its interpolation) come with the ``[weather]`` extra
and are imported only here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ballooncomp.core.errors import ConfigError

GRAVITY = 9.80665  # m/s², the WMO standard: geopotential / GRAVITY = geopotential height
EARTH_RADIUS_M = 6_371_000.0

U_NAMES = ("u", "u_component_of_wind", "ugrd", "UGRD", "u-component_of_wind_isobaric", "U")
V_NAMES = ("v", "v_component_of_wind", "vgrd", "VGRD", "v-component_of_wind_isobaric", "V")
GEOPOTENTIAL = ("z", "geopotential")  # m²/s²
GEOPOTENTIAL_HEIGHT = ("gh", "hgt", "HGT", "geopotential_height", "Geopotential_height_isobaric")
LATITUDE = ("latitude", "lat")
LONGITUDE = ("longitude", "lon")
TIME = ("valid_time", "time", "time1")
PRESSURE = ("pressure_level", "isobaric", "isobaricInhPa", "level", "plev", "lev")
HEIGHT = ("height", "heightAboveGround", "altitude", "height_above_ground")
MEMBER = ("number", "member", "realization", "ens")


def xarray() -> Any:
    try:
        import xarray
    except ImportError:
        raise ConfigError(
            ["model grids need xarray: install the extra with pip install 'ballooncomp[weather]'"]
        ) from None
    return xarray


@dataclass(frozen=True)
class Columns:
    """The grid's wind at P points of the map: (members, times, points, levels) arrays."""

    times: np.ndarray  # datetime64[s], (T,)
    height_m: np.ndarray  # m above mean sea level, (M, T, P, L)
    u_ms: np.ndarray
    v_ms: np.ndarray

    @property
    def num_members(self) -> int:
        return self.u_ms.shape[0]


def standard_height(pressure_hpa: np.ndarray) -> np.ndarray:
    """Height (m) of a pressure in the ICAO standard atmosphere's troposphere."""
    return 44330.77 * (1.0 - (np.asarray(pressure_hpa) / 1013.25) ** 0.190263)


def points(
    latitude: float, longitude: float, east_m: np.ndarray, north_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Latitudes and longitudes of points ``east_m``, ``north_m`` from a centre (a local
    tangent plane: exact enough over a competition area of tens of kilometres)."""
    latitudes = latitude + np.rad2deg(np.asarray(north_m) / EARTH_RADIUS_M)
    scale = EARTH_RADIUS_M * np.cos(np.deg2rad(latitude))
    return latitudes, longitude + np.rad2deg(np.asarray(east_m) / scale)


PRESSURE_UNITS = {"hpa", "pa", "mbar", "millibar", "millibars", "mb", "hectopascal", "pascal"}
HEIGHT_UNITS = {"m", "metre", "metres", "meter", "meters", "km"}


def _is_pressure(coordinate: Any, name: str, kind: str, label: str) -> bool:
    if kind != "auto":
        return kind == "pressure"
    units = str(coordinate.attrs.get("units", "")).strip().lower()
    if units in PRESSURE_UNITS:
        return True
    if units in HEIGHT_UNITS:
        if units == "km":
            raise ConfigError([f"{label}: height levels in km; give them in metres"])
        return False
    if name in HEIGHT:
        return False
    if name in PRESSURE:
        return True
    raise ConfigError(
        [
            f"{label}: cannot tell whether level {name!r} (units {units or 'none'}) is pressure "
            "or height; set the wind's levels: pressure or levels: height"
        ]
    )


def _around(grid: np.ndarray, wanted: np.ndarray) -> slice:
    """A slice of a sorted coordinate covering ``wanted`` with two grid cells to spare."""
    spacing = float(np.median(np.abs(np.diff(np.sort(grid))))) if len(grid) > 1 else 0.0
    return slice(float(wanted.min()) - 2 * spacing, float(wanted.max()) + 2 * spacing)


def _find(names: tuple[str, ...], present: Any, what: str, label: str, given: str | None) -> str:
    if given is not None:
        if given not in present:
            raise ConfigError([f"{label}: no {what} named {given!r}; it has {', '.join(present)}"])
        return given
    found = next((name for name in names if name in present), None)
    if found is None:
        raise ConfigError(
            [
                f"{label}: no {what} among {', '.join(present)}; name it in the wind's "
                f"`variables` (looked for {', '.join(names)})"
            ]
        )
    return found


def read_columns(
    path: str | Path,
    latitudes: np.ndarray,
    longitudes: np.ndarray,
    *,
    variables: dict[str, str] | None = None,
    heights: Literal["msl", "agl"] = "agl",
    ground_m: float = 0.0,
    member: int | Literal["all"] = "all",
    level_kind: Literal["auto", "pressure", "height"] = "auto",
) -> Columns:
    """u, v and level heights at the given points, interpolated bilinearly on the grid.

    ``heights``: what height levels measure from (pressure levels give heights above MSL).
    ``member``: one ensemble member's index, or all of them. ``level_kind``: pressure or
    height levels; ``auto`` reads the level coordinate's ``units`` (hPa, Pa, mbar → pressure;
    m, km → height), else its name.
    """
    xr = xarray()
    label = str(path)
    variables = dict(variables or {})
    try:
        data = xr.open_dataset(path)
    except FileNotFoundError:
        raise ConfigError([f"file not found: {path}"]) from None
    except Exception as error:  # the engines raise many types for an unreadable file
        raise ConfigError([f"{label} is not a NetCDF file xarray can read: {error}"]) from None
    with data:
        names = list(data.data_vars)
        u_name = _find(U_NAMES, names, "u wind variable", label, variables.get("u"))
        v_name = _find(V_NAMES, names, "v wind variable", label, variables.get("v"))
        u, v = data[u_name], data[v_name]
        dims = list(u.dims)
        lat = _find(LATITUDE, dims, "latitude dimension", label, variables.get("latitude"))
        lon = _find(LONGITUDE, dims, "longitude dimension", label, variables.get("longitude"))
        time = next((name for name in (variables.get("time"), *TIME) if name in dims), None)
        member_dim = next((name for name in MEMBER if name in dims), None)
        level = next((n for n in (variables.get("level"), *PRESSURE, *HEIGHT) if n in dims), None)
        if level is None:
            raise ConfigError(
                [
                    f"{label}: {u_name} has no level dimension ({', '.join(dims)}); name it in "
                    "`variables.level`"
                ]
            )
        extra = set(dims) - {lat, lon, time, member_dim, level}
        if extra:
            raise ConfigError(
                [
                    f"{label}: {u_name} has dimensions {sorted(extra)} besides "
                    "time, level, latitude, longitude and member"
                ]
            )
        lons = np.asarray(longitudes, dtype=np.float64)
        grid_lons = np.sort(np.asarray(data[lon].values, dtype=np.float64))
        # the site's longitudes in the grid's convention: 0–360° or −180–180°
        lons = lons % 360.0 if grid_lons.max() > 180.0 else (lons + 180.0) % 360.0 - 180.0
        spacing = float(np.median(np.diff(grid_lons))) if len(grid_lons) > 1 else 0.0
        in_seam = (lons < grid_lons[0]).any() or (lons > grid_lons[-1]).any()
        if in_seam and len(grid_lons) > 3 and grid_lons[-1] - grid_lons[0] + 1.5 * spacing >= 360:
            # a global grid and a site across its seam (0° on a 0–360° grid, 180° on the
            # other): its last columns and its first ones one turn on, side by side (only
            # these few columns, so a large file is still not loaded whole)
            data = data.sortby(lon)
            tail = data.sel({lon: slice(grid_lons[-1] - 3 * spacing, None)})
            head = data.isel({lon: slice(0, 3)})
            data = xr.concat([tail, head.assign_coords({lon: head[lon] + 360.0})], dim=lon)
            lons = np.where(lons < grid_lons[0] + 180.0, lons + 360.0, lons)
            u, v = data[u_name], data[v_name]
        where = {
            lat: xr.DataArray(np.asarray(latitudes, dtype=np.float64), dims="point"),
            lon: xr.DataArray(lons, dims="point"),
        }
        fields = [u, v]
        pressure = _is_pressure(data[level], level, level_kind, label)
        if pressure:
            geo = next((n for n in GEOPOTENTIAL if n in names), None)
            height_name = next((n for n in GEOPOTENTIAL_HEIGHT if n in names), None)
            if geo is not None or height_name is not None:
                fields.append(data[geo or height_name] / (GRAVITY if geo else 1.0))
        count = 1 if member_dim is None else data.sizes[member_dim]
        if member != "all" and not 0 <= member < count:
            raise ConfigError(
                [f"{label}: member {member} does not exist; it has {count} (0–{count - 1})"]
            )
        order = [d for d in (member_dim, time) if d is not None] + ["point", level]
        out = []
        for name in (lat, lon):
            grid, wanted = data[name].values, where[name].values
            if wanted.min() < grid.min() or wanted.max() > grid.max():
                raise ConfigError(
                    [
                        f"{label}: the site lies outside the grid ({name} {wanted.min():.3f} to "
                        f"{wanted.max():.3f}, the file covers {grid.min():.3f} to "
                        f"{grid.max():.3f}); give a file that covers the site's area"
                    ]
                )
        box = {
            lat: _around(data[lat].values, where[lat].values),
            lon: _around(data[lon].values, where[lon].values),
        }
        for field in fields:
            # only the cells around the site are read: a large file is never loaded whole
            field = field.sortby(lat).sortby(lon).sel(box)
            if member_dim is not None and member != "all":
                field = field.isel({member_dim: [member]})
            try:
                picked = field.interp(where, method="linear").transpose(*order).values
            except (ValueError, KeyError, IndexError) as error:
                raise ConfigError(
                    [
                        f"{label}: {field.name or 'a variable'} cannot be read at the site with "
                        f"dimensions {list(field.dims)} (u has {dims}): {error}"
                    ]
                ) from None
            if member_dim is None:
                picked = picked[None]
            if time is None:
                picked = picked[:, None]
            out.append(np.asarray(picked, dtype=np.float64))
        levels = np.asarray(data[level].values, dtype=np.float64)
        times = (
            np.asarray(data[time].values).astype("datetime64[s]")
            if time is not None
            else np.array(["1970-01-01T00:00:00"], dtype="datetime64[s]")
        )
    u_ms, v_ms = out[0], out[1]
    if np.isnan(u_ms).any() or np.isnan(v_ms).any():
        raise ConfigError(
            [
                f"{label}: the site lies outside the grid or the grid has missing winds there; "
                "give a file that covers the site's area"
            ]
        )
    if pressure:
        if len(out) > 2:
            height = out[2]
        else:
            hpa = levels / 100.0 if levels.max() > 2000.0 else levels  # Pa → hPa
            height = np.broadcast_to(standard_height(hpa), u_ms.shape)
    else:
        height = np.broadcast_to(levels + (ground_m if heights == "agl" else 0.0), u_ms.shape)
    if np.isnan(height).any():
        raise ConfigError([f"{label}: level heights missing at the site"])
    order = np.argsort(height, axis=-1)  # pressure levels run downwards

    def upwards(values: np.ndarray) -> np.ndarray:
        return np.take_along_axis(np.broadcast_to(values, u_ms.shape), order, axis=-1)

    return Columns(times, upwards(height), upwards(u_ms), upwards(v_ms))
