"""The terrain figures with another ISO 8608 waviness w and roughness scale (docs/model_structure.md,
candidate 7): terrain.surface_lines patched for this process only (the scenarios have no
waviness field). A measurement script, not part of the package.

    python docs/model_structure/terrain_waviness.py MACHINE W GD_SCALE
"""
import sys, functools
from boom_roll_sim import terrain
from boom_roll_sim.identify import terrain_figures
from boom_roll_sim.machine import load_machine
orig = terrain.surface_lines
w, scale = float(sys.argv[2]), float(sys.argv[3])
def patched(length, dx, gd0, lateral, rng, **kw):
    return orig(length, dx, gd0 * scale, lateral, rng, waviness=w, **kw)
terrain.surface_lines = patched
out = terrain_figures(load_machine(sys.argv[1]), (0, 1))
print(sys.argv[1:], ' '.join(f'{k}={out[k]:.3g}' for k in ('terrain_chassis_rate_mild','terrain_boom_rate_mild','terrain_chassis_rate_medium','terrain_boom_rate_medium','terrain_r2_medium')))
