"""Where the terrain's filtered roll rates have their power (docs/model_structure.md, the new
structure): one medium pass at 0 A, height control off, seed 0; the StDev of the study-filtered
chassis, relative and boom-to-ground roll rates and their power per frequency band, and the
StDev of the relative roll. A measurement script, not part of the package.

    python docs/model_structure/terrain_spectrum.py [MACHINE]
"""
import sys, dataclasses, math
import numpy as np
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.identify import _run
from boom_roll_sim.metrics import filtered_angle_rate
m = load_machine(sys.argv[1] if len(sys.argv) > 1 else '30m')
keep = []
base = load_scenario('terrain_medium', m)
off = dataclasses.replace(base, height_control=False)
ms = _run(m, [off], [0], [0.0], 60.0, keep=keep)
s = keep[0]
print(ms[0]['std_boom_roll_rate_rad_s']*57.3, ms[0]['std_chassis_roll_rate_rad_s']*57.3)
grid = np.arange(0, 60, 0.1)
_, cr = filtered_angle_rate(s.chassis_t, s.chassis_roll, grid)
_, br = filtered_angle_rate(s.boom_t, s.boom_roll, grid)
w = grid > 5
f = np.fft.rfftfreq(w.sum(), 0.1)
for name, x in (('chassis', cr[w]), ('rel', br[w]), ('ground', (cr+br)[w])):
    P = np.abs(np.fft.rfft(x - x.mean()))**2
    P /= P.sum()
    bands = [(0,0.1),(0.1,0.2),(0.2,0.3),(0.3,0.5),(0.5,0.8),(0.8,1.2),(1.2,2),(2,5)]
    print(name, f'{np.std(x)*57.3:.2f}', ' '.join(f'{lo}-{hi}:{P[(f>=lo)&(f<hi)].sum()*100:.0f}%' for lo,hi in bands))
# true rel roll stats
print('rel roll std deg', np.std(s.boom_roll[s.boom_t>5])*57.3, 'max', np.max(np.abs(s.boom_roll))*57.3)
