"""Measure the error of interpolating WMMHR-2025's crust (degrees 16-133) bilinearly from nodes
0.05 degrees apart (`world.lithosphere.synthesis_cell_deg`), as geonav's grid builder does,
against direct synthesis, at 400 random points of the paper's map (lon 90..135, lat -35..-10).
Uses the `wmmhr` package itself for every value, so the number is a property of the field, not
of geonav's code (which tests/data's reference vectors check separately).

    python3 -m venv /tmp/refvenv && /tmp/refvenv/bin/pip install wmmhr==1.2.4
    /tmp/refvenv/bin/python tools/measure_crust_interpolation.py
"""
import warnings, time, random; warnings.filterwarnings("ignore")
import numpy as np
from wmmhr import wmmhr_calc
def crust(lat, lon):
    out=[]
    for nmax in (133,15):
        m=wmmhr_calc(nmax=nmax); m.setup_time(2025,6,1); m.setup_env(lat, lon, np.zeros_like(lat))
        out.append(np.array([np.ravel(m.get_Bx()),np.ravel(m.get_By()),np.ravel(m.get_Bz())]))
    return out[0]-out[1]
rng=random.Random(5)
t=time.time()
N=400; cell=0.05
lats=[];lons=[]
for _ in range(N):
    lats.append(rng.uniform(-35,-10)); lons.append(rng.uniform(90,135))
lats=np.array(lats); lons=np.array(lons)
lat0=np.floor(lats/cell)*cell; lon0=np.floor(lons/cell)*cell
tx=(lons-lon0)/cell; ty=(lats-lat0)/cell
d=crust(lats,lons)
a=crust(lat0,lon0); b=crust(lat0,lon0+cell); c=crust(lat0+cell,lon0); e=crust(lat0+cell,lon0+cell)
interp=(a*(1-tx)+b*tx)*(1-ty)+(c*(1-tx)+e*tx)*ty
err=interp-d
print("time",time.time()-t)
print("rms of crust |B|", np.sqrt((d**2).sum(0).mean()))
print("interp err rms per comp", np.sqrt((err**2).mean(1)), "max", np.abs(err).max())
