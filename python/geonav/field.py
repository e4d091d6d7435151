"""IGRF-14 from Python, as numpy arrays."""

from __future__ import annotations

import numpy as np

from geonav import _geonav

ELEMENTS = ("X", "Y", "Z", "H", "F", "D", "I")
"""The field's elements: X (north), Y (east), Z (down), H, F in nT; D, I in degrees."""


def field(lon, lat, date=None, alt_km=0.0):
    """The field at points: ``lon``, ``lat`` in degrees (scalars or arrays that broadcast).

    Returns a dict of the seven ``ELEMENTS``, each an array of the points' shape (floats for
    scalar inputs). ``date`` is ``YYYY-MM-DD`` (default 2025-01-01), ``alt_km`` the altitude
    above the WGS-84 ellipsoid.
    """
    lon, lat = np.broadcast_arrays(np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64))
    values = _geonav.field(lon.ravel().tolist(), lat.ravel().tolist(), date, float(alt_km))
    values = values.reshape(lon.shape + (7,))
    if lon.ndim == 0:
        return {k: float(values[i]) for i, k in enumerate(ELEMENTS)}
    return {k: values[..., i] for i, k in enumerate(ELEMENTS)}


def field_grid(lon, lat, date=None, alt_km=0.0):
    """The field over the grid of 1-D ``lon`` x ``lat`` (degrees).

    Returns a dict with ``lon`` and ``lat`` and the seven ``ELEMENTS``, each
    ``[len(lat), len(lon)]`` (rows are latitudes, as ``numpy.meshgrid`` lays them out).
    """
    lon = np.asarray(lon, dtype=np.float64).ravel()
    lat = np.asarray(lat, dtype=np.float64).ravel()
    values = _geonav.field_grid(lon.tolist(), lat.tolist(), date, float(alt_km))
    out = {"lon": lon, "lat": lat}
    out.update({k: values[..., i] for i, k in enumerate(ELEMENTS)})
    return out
