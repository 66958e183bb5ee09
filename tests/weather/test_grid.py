"""Model grids from NetCDF (built here with xarray): the ERA5 and GFS layouts, interpolation in
space, height and time, ensemble members."""

from __future__ import annotations

import numpy as np
import pytest

from ballooncomp import ConfigError, load_scenario
from ballooncomp.weather.grid import GRAVITY, standard_height
from ballooncomp.world import World

xr = pytest.importorskip("xarray")
pytest.importorskip("netCDF4")
pytest.importorskip("scipy")

LEVELS_HPA = np.array([1000.0, 925.0, 850.0])
HEIGHTS = np.array([100.0, 800.0, 1500.0])  # geopotential heights of those levels, m


def era5(path, *, members: int = 0, u_by_time=(5.0, 9.0), lon_shift: float = 0.0) -> None:
    """An ERA5-like file: u east grows with height and time; v is 2 m/s north everywhere, plus
    1 m/s per degree of latitude (so space interpolation shows)."""
    times = np.array(["2024-05-22T06:00", "2024-05-22T07:00"], dtype="datetime64[ns]")
    lat = np.array([49.0, 48.0, 47.0])  # ERA5 runs north to south
    lon = np.array([15.0, 16.0, 17.0]) + lon_shift
    shape = (2, 3, 3, 3)
    u = np.zeros(shape)
    for t, base in enumerate(u_by_time):
        u[t] = (base + np.arange(3) * 1.0)[:, None, None]  # +1 m/s per level
    v = np.broadcast_to((2.0 + (lat - 48.0))[None, None, :, None], shape).copy()
    z = np.broadcast_to((HEIGHTS * GRAVITY)[None, :, None, None], shape).copy()
    dims = ("valid_time", "pressure_level", "latitude", "longitude")
    data = {"u": (dims, u), "v": (dims, v), "z": (dims, z)}
    coords = {"valid_time": times, "pressure_level": LEVELS_HPA, "latitude": lat, "longitude": lon}
    dataset = xr.Dataset(data, coords=coords)
    if members:
        dataset = xr.concat(
            [dataset.assign(u=dataset.u * (1 + m)) for m in range(members)], dim="number"
        ).assign_coords(number=np.arange(members))
    dataset.to_netcdf(path)


def scenario(path, **wind) -> dict:
    return {
        "site": {
            "size_m": 10_000,
            "floor_m": 100,
            "ceiling_m": 1500,
            "altitudes": "msl",
            "step_s": 60,
            "latitude": 48.0,
            "longitude": 16.0,
        },
        "wind": {"kind": "model", "file": str(path), "shape": [3, 3, 3], **wind},
        "task": {"id": "jdg"},
        "max_steps": 120,
    }


def test_an_era5_file_gives_a_time_varying_grid_wind(tmp_path):
    path = tmp_path / "era5.nc"
    era5(path)
    wind = load_scenario(scenario(path)).build_wind()
    assert wind.steps.tolist() == [0, 60]  # 06:00 and 07:00 with one-minute steps
    # stations at 100, 800, 1500 m MSL = the three levels: u = 5, 6, 7 m/s at 06:00
    table = wind.tables[0, 0].reshape(3, 3, 3)
    scale = 60 / 10_000
    np.testing.assert_allclose(table[1, 1].real, np.array([5.0, 6.0, 7.0]) * scale)
    # v: 2 m/s at 48° N; the site's north edge lies 5 km north, 5 km / 111.2 km per degree
    north = 5_000 / 6_371_000 * 180 / np.pi
    np.testing.assert_allclose(table[1, 2].imag, (2.0 + north) * scale, rtol=1e-9)
    np.testing.assert_allclose(
        wind.tables[0, 1].reshape(3, 3, 3)[1, 1].real, np.array([9, 10, 11]) * scale
    )


def test_the_start_time_blends_the_models_times(tmp_path):
    path = tmp_path / "era5.nc"
    era5(path)
    wind = load_scenario(scenario(path, start="2024-05-22T06:30")).build_wind()
    assert wind.steps.tolist() == [0, 30]
    np.testing.assert_allclose(wind.tables[0, 0].reshape(3, 3, 3)[1, 1, 0].real, 7.0 * 60 / 10_000)
    # the world blends linearly between keyframes: at step 15, u = 7 + (9 − 7) / 2 at the floor
    world = World(wind, max_steps=100)
    world.set_steps(15)
    np.testing.assert_allclose(
        world.wind_at(np.array([0.5, 0.5, 0.0]).reshape(3, 1, 1)).real, 8 * 0.006
    )
    with pytest.raises(ConfigError, match=r"wind.start: 2024-05-22T09:00:00 lies outside"):
        load_scenario(scenario(path, start="2024-05-22T09:00"))


def test_members_make_an_ensemble_drawn_per_episode(tmp_path):
    path = tmp_path / "ens.nc"
    era5(path, members=3)
    data = scenario(path)
    wind = load_scenario(data).build_wind()
    assert wind.num_members == 3
    world = World(wind, num_envs=64, max_steps=120)
    rngs = [np.random.default_rng([5, env]) for env in range(64)]
    world.reset(slice(None), np.array([0.5, 0.5, 0.0]), 0.01, rngs)
    assert set(world.member.tolist()) == {0, 1, 2}
    floor = world.wind_at(np.full((3, 64, 1), 0.5) * [[[1.0]], [[1.0]], [[0.0]]])[:, 0].real
    np.testing.assert_allclose(floor, 5.0 * (1 + world.member) * 0.006)
    one = load_scenario({**data, "wind": {**data["wind"], "member": 2}}).build_wind()
    assert one.num_members == 1
    np.testing.assert_allclose(one.tables[0], wind.tables[2])


def test_a_0_to_360_grid_and_standard_heights(tmp_path):
    path = tmp_path / "gfs.nc"
    times = np.array(["2024-05-22T06:00"], dtype="datetime64[ns]")
    lon = np.array([355.0, 356.0, 357.0])  # a 0–360° grid; the site lies at −4° east
    dims = ("time", "isobaric", "lat", "lon")
    u = np.broadcast_to(np.array([3.0, 4.0, 5.0])[None, :, None, None], (1, 3, 2, 3)).copy()
    xr.Dataset(
        {"ugrd": (dims, u), "vgrd": (dims, np.zeros_like(u))},
        coords={"time": times, "isobaric": LEVELS_HPA * 100, "lat": [47.0, 49.0], "lon": lon},
    ).to_netcdf(path)
    data = scenario(path, extend=True)
    data["site"] = {**data["site"], "longitude": -4.0}
    wind = load_scenario(data).build_wind()
    # no geopotential: the standard atmosphere places 1000, 925, 850 hPa (given in Pa)
    lowest, low, high = standard_height(LEVELS_HPA)
    assert 100 < lowest < 120 and 750 < low < 770 and 1450 < high < 1470
    column = wind.tables[0, 0].reshape(3, 3, 3)[1, 1].real * 10_000 / 60
    # the floor (100 m) lies below 1000 hPa's 111 m: extended, it holds that level's 3 m/s;
    # 800 m lies between 925 hPa (4 m/s) and 850 hPa (5 m/s)
    np.testing.assert_allclose(column[:2], [3.0, 4.0 + (800 - low) / (high - low)])


def test_bad_grids_say_what_is_wrong(tmp_path):
    path = tmp_path / "era5.nc"
    era5(path, lon_shift=40.0)
    with pytest.raises(ConfigError, match="the site lies outside the grid"):
        load_scenario(scenario(path))
    era5(path)
    no_place = scenario(path)
    del no_place["site"]["latitude"]
    with pytest.raises(ConfigError, match="give site.latitude and site.longitude"):
        load_scenario(no_place)
    with pytest.raises(ConfigError, match="no u wind variable named 'wind_u'"):
        load_scenario(scenario(path, variables={"u": "wind_u"}))
    (tmp_path / "junk.nc").write_text("not netcdf")
    with pytest.raises(ConfigError, match="not a NetCDF file xarray can read"):
        load_scenario(scenario(tmp_path / "junk.nc"))
    high = scenario(path)
    high["site"]["ceiling_m"] = 3000
    with pytest.raises(ConfigError, match="reaches only 1500 m MSL"):
        load_scenario(high)


def global_grid(path, lon: np.ndarray) -> None:
    """A global grid whose u is 5 + cos(longitude): smooth across any seam."""
    times = np.array(["2024-05-22T06:00"], dtype="datetime64[ns]")
    dims = ("time", "level", "lat", "lon")
    east = np.broadcast_to(5 + np.cos(np.deg2rad(lon))[None, None, None, :], (1, 2, 3, len(lon)))
    data = xr.Dataset(
        {"u": (dims, east.copy()), "v": (dims, np.zeros(east.shape))},
        coords={"time": times, "level": [0.0, 3000.0], "lat": [47.0, 48.0, 49.0], "lon": lon},
    )
    data["level"].attrs["units"] = "m"
    data.to_netcdf(path)


@pytest.mark.parametrize(
    ("site", "grid"),
    [
        (-0.01, "0-360"),
        (359.99, "0-360"),
        (0.3, "0-360"),
        (179.99, "-180-180"),
        (-179.99, "-180-180"),
        (200.0, "-180-180"),
    ],
)
def test_a_site_on_a_global_grids_seam(tmp_path, site, grid):
    lon = np.arange(0.0, 360.0, 1.0) if grid == "0-360" else np.arange(-180.0, 180.0, 1.0)
    global_grid(tmp_path / "g.nc", lon)
    data = scenario(tmp_path / "g.nc", shape=[1, 1, 2], heights="msl")
    data["site"] = {**data["site"], "longitude": site}
    u = load_scenario(data).build_wind().tables[0, 0].real * 10_000 / 60
    # one station column reads the site's centre; linear between whole degrees, within 1e-4
    np.testing.assert_allclose(u, 5 + np.cos(np.deg2rad(site)), atol=1e-4)


def test_level_kinds_from_units_or_said(tmp_path):
    path = tmp_path / "h.nc"
    times = np.array(["2024-05-22T06:00"], dtype="datetime64[ns]")
    dims = ("time", "h_agl", "latitude", "longitude")
    u = np.broadcast_to(np.array([1.0, 2.0, 3.0])[None, :, None, None], (1, 3, 2, 2)).copy()
    dataset = xr.Dataset(
        {"u": (dims, u), "v": (dims, np.zeros_like(u))},
        coords={
            "time": times,
            "h_agl": [0.0, 700.0, 1500.0],
            "latitude": [47.0, 49.0],
            "longitude": [15.0, 17.0],
        },
    )
    dataset.to_netcdf(path)
    data = scenario(path, variables={"level": "h_agl"}, heights="msl")
    with pytest.raises(ConfigError, match="cannot tell whether level 'h_agl'"):
        load_scenario(data)
    wind = load_scenario({**data, "wind": {**data["wind"], "levels": "height"}}).build_wind()
    column = wind.tables[0, 0].reshape(3, 3, 3)[1, 1].real * 10_000 / 60
    np.testing.assert_allclose(column, [1.0 + 100 / 700, 2.0 + 100 / 800, 3.0])  # 100, 800, 1500 m
    dataset["h_agl"].attrs["units"] = "m"
    dataset.to_netcdf(tmp_path / "h2.nc")
    by_units = load_scenario(
        scenario(tmp_path / "h2.nc", variables={"level": "h_agl"}, heights="msl")
    )
    np.testing.assert_allclose(by_units.build_wind().tables, wind.tables)
