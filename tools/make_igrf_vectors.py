"""Generate the IGRF-14 reference vectors in common/tests/data/igrf14_reference.csv.

Run once (the output is committed):
    python3 -m venv /tmp/refvenv && /tmp/refvenv/bin/pip install ppigrf==2.1.0 pandas
    /tmp/refvenv/bin/python tools/make_igrf_vectors.py > common/tests/data/igrf14_reference.csv

ppigrf 2.1.0 ships the official IGRF-14 coefficients (IGRF14.shc). `ppigrf.igrf` takes
geodetic (WGS84) coordinates and returns east, north, up components in nT; here
X = north, Y = east, Z = down = -up.
"""
import datetime as dt
import math
import random

import ppigrf

rng = random.Random(20250101)
points = []
# Inside the paper's map (lon 90..135, lat -35..-10), at the default epoch and altitude.
for _ in range(24):
    points.append((rng.uniform(90, 135), rng.uniform(-35, -10), 0.0, dt.date(2025, 1, 1)))
# The map's corners.
for lon in (90.0, 135.0):
    for lat in (-35.0, -10.0):
        points.append((lon, lat, 0.0, dt.date(2025, 1, 1)))
# Outside the map: the paper's Atlantic study region and points around the globe.
for _ in range(6):
    points.append((rng.uniform(-43, -33), rng.uniform(10, 20), 0.0, dt.date(2025, 1, 1)))
for lon, lat in [(0.0, 51.5), (-70.0, -30.0), (150.0, 60.0), (20.0, -75.0), (-120.0, 35.0), (45.0, 0.0)]:
    points.append((lon, lat, 0.0, dt.date(2025, 1, 1)))
# Other dates inside IGRF-14's 2020-2030 span, and altitudes above the surface.
for date in (dt.date(2020, 1, 1), dt.date(2022, 6, 15), dt.date(2027, 3, 1), dt.date(2029, 12, 31)):
    for _ in range(3):
        points.append((rng.uniform(90, 135), rng.uniform(-35, -10), 0.0, date))
for alt in (1.0, 10.0, 100.0):
    for _ in range(2):
        points.append((rng.uniform(90, 135), rng.uniform(-35, -10), alt, dt.date(2025, 1, 1)))

print("lon_deg,lat_deg,alt_km,date,x_nt,y_nt,z_nt,h_nt,f_nt,d_deg,i_deg")
for lon, lat, alt, date in points:
    be, bn, bu = ppigrf.igrf(lon, lat, alt, dt.datetime(date.year, date.month, date.day))
    x, y, z = float(bn.squeeze()), float(be.squeeze()), -float(bu.squeeze())
    h = math.hypot(x, y)
    f = math.sqrt(x * x + y * y + z * z)
    d = math.degrees(math.atan2(y, x))
    i = math.degrees(math.atan2(z, h))
    print(f"{lon:.6f},{lat:.6f},{alt:.3f},{date.isoformat()},{x:.4f},{y:.4f},{z:.4f},{h:.4f},{f:.4f},{d:.6f},{i:.6f}")
