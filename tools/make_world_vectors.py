"""Generate the disturbed world's reference vectors in common/tests/data/: the crust of
WMMHR-2025 (degrees 16-133) from the `wmmhr` package, and the Sq field of DIFI-8 from `pyDIFI`.

Run once (the outputs are committed):
    python3 -m venv /tmp/refvenv && /tmp/refvenv/bin/pip install wmmhr==1.2.4 pyDIFI==8.1.5
    /tmp/refvenv/bin/python tools/make_world_vectors.py common/tests/data

The crust at a point is wmmhr's field with nmax=133 minus nmax=15 (its secular variation is zero
above degree 15, so the date does not matter). `getSQfield` takes geodetic coordinates and UT
and returns X (north), Y (east), Z (down) in nT; F10.7 is given, as geonav's config gives it.
"""
import random
import sys
import warnings

import numpy as np
from DIFI import getSQfield
from wmmhr import wmmhr_calc

warnings.filterwarnings("ignore")
out = sys.argv[1] if len(sys.argv) > 1 else "common/tests/data"
rng = random.Random(20261219)


def wmmhr(nmax, lon, lat, alt):
    m = wmmhr_calc(nmax=nmax)
    m.setup_time(2025, 6, 1)
    m.setup_env(lat, lon, alt)
    return np.array([float(np.ravel(f())[0]) for f in (m.get_Bx, m.get_By, m.get_Bz)])


points = [(rng.uniform(90, 135), rng.uniform(-35, -10), 0.0) for _ in range(20)]
points += [(rng.uniform(-43, -23), rng.uniform(10, 20), 0.0) for _ in range(4)]
points += [(0.0, 51.5, 0.0), (-70.0, -30.0, 2.0), (150.0, 60.0, 0.0), (45.0, 0.5, 5.0)]
with open(f"{out}/wmmhr_crust_reference.csv", "w") as f:
    f.write("lon,lat,alt_km,x_nt,y_nt,z_nt\n")
    for lon, lat, alt in points:
        c = wmmhr(133, lon, lat, alt) - wmmhr(15, lon, lat, alt)
        f.write(f"{lon:.6f},{lat:.6f},{alt},{c[0]:.6f},{c[1]:.6f},{c[2]:.6f}\n")

with open(f"{out}/difi8_sq_reference.csv", "w") as f:
    f.write("lon,lat,year,month,day,hour,minute,f107,x_nt,y_nt,z_nt\n")
    for _ in range(24):
        lon, lat = rng.uniform(90, 135), rng.uniform(-35, -10)
        y, mo, d = rng.choice([2015, 2019, 2023, 2024, 2025]), rng.randint(1, 12), rng.randint(1, 28)
        h, mi, f107 = rng.randint(0, 23), rng.randint(0, 59), rng.choice([70.0, 120.0, 150.0, 200.0])
        b = getSQfield(lat, lon, y, mo, d, h, mi, h=0, f107_1=f107, model_name="difi8")
        f.write(f"{lon:.6f},{lat:.6f},{y},{mo},{d},{h},{mi},{f107},{b['X'][0]:.6f},{b['Y'][0]:.6f},{b['Z'][0]:.6f}\n")
