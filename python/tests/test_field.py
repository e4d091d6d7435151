"""geonav.field and field_grid against ``geonav field`` (the same IGRF-14 synthesis)."""

import numpy as np
import pytest

import geonav

KEYS = {"X": "x_nt", "Y": "y_nt", "Z": "z_nt", "H": "h_nt", "F": "f_nt", "D": "d_deg", "I": "i_deg"}


@pytest.mark.parametrize("lon,lat,date,alt", [(10.0, 50.0, None, 0.0), (-120.5, -33.2, "2021-06-30", 12.0)])
def test_field_at_a_point_is_geonav_fields(lon, lat, date, alt, run_geonav):
    ours = geonav.field(lon, lat, date=date, alt_km=alt)
    args = ["field", "--lon", lon, "--lat", lat, "--alt-km", alt, "--json"] + (["--date", date] if date else [])
    theirs = run_geonav(*args, json_out=True)
    for k, key in KEYS.items():
        assert ours[k] == pytest.approx(theirs[key], rel=1e-12, abs=1e-9)


def test_arrays_broadcast_and_the_grid_agrees_with_points():
    lon = np.linspace(100.0, 110.0, 6)
    lat = np.linspace(20.0, 30.0, 4)
    grid = geonav.field_grid(lon, lat)
    assert grid["F"].shape == (4, 6)
    lons, lats = np.meshgrid(lon, lat)
    points = geonav.field(lons, lats)
    for k in geonav.ELEMENTS:
        np.testing.assert_allclose(points[k], grid[k], rtol=1e-12)
    assert 20_000 < points["F"].min() < points["F"].max() < 70_000


def test_bad_coordinates_and_dates_are_named():
    with pytest.raises(ValueError, match="latitude 95"):
        geonav.field(0.0, 95.0)
    with pytest.raises(ValueError, match="YYYY-MM-DD"):
        geonav.field(0.0, 0.0, date="yesterday")
    with pytest.raises(ValueError, match="outside the span"):
        geonav.field(0.0, 0.0, date="2035-01-01")
