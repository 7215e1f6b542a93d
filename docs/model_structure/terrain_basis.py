"""Why a seeded terrain differs between library versions (docs/model_structure.md): one set of
surface lines from `terrain.surface_lines` (seed [0, 123, 2]) and the eigenvectors of the lines'
coherence matrix at 0.05 / 0.5 / 3 cycles/m, then the same lines with the symmetric square root
V sqrt(lam) V^T. Run it with .venv and .venv-noble and compare. A measurement script.

    python docs/model_structure/terrain_basis.py
"""
import numpy as np, sys
from boom_roll_sim import terrain
lateral = (1.5, -1.5, 12.5, 7.0, -7.0, -12.5)
rng = np.random.default_rng([0, 123, 2])
lines = terrain.surface_lines(500.0, 0.05, 4096e-6, lateral, rng)
print(np.__version__, lines[:, 1000])
# eigenvectors of one bin
nb = np.array([0.05, 0.5, 3.0])
y = np.asarray(lateral); dist = np.abs(y[:, None] - y[None, :])
C = np.empty((nb.size, 6, 6))
for i in range(6):
    for j in range(i, 6):
        C[:, i, j] = C[:, j, i] = terrain.isotropic_coherence(nb, float(dist[i, j]), 2.0)
lam, V = np.linalg.eigh(C)
np.set_printoptions(precision=4, suppress=True)
print(lam); print(V[1])
# the symmetric root: basis-free
import math
def lines_sym(length, dx, gd0, lat, rng, n_min=0.01, n_max=10.0, waviness=2.0):
    y = np.asarray(lat, dtype=float); k = y.size
    n_pts = int(math.ceil(length / dx)) + 1
    n_fft = 1 << int(math.ceil(math.log2(max(n_pts, 16))))
    n = np.fft.rfftfreq(n_fft, dx); dn = n[1] - n[0]
    band = (n >= n_min) & (n <= n_max); nb = n[band]
    amp = np.sqrt(2.0 * terrain.iso8608_psd(nb, gd0, waviness) * dn)
    dist = np.abs(y[:, None] - y[None, :])
    C = np.empty((nb.size, k, k))
    for i in range(k):
        for j in range(i, k):
            C[:, i, j] = C[:, j, i] = terrain.isotropic_coherence(nb, float(dist[i, j]), waviness)
    lam, V = np.linalg.eigh(C)
    L = np.einsum('fik,fk,fjk->fij', V, np.sqrt(np.clip(lam, 0.0, None)), V)
    xi = (rng.standard_normal((nb.size, k)) + 1j * rng.standard_normal((nb.size, k))) / math.sqrt(2.0)
    Z = np.zeros((k, n.size), dtype=complex)
    Z[:, band] = (amp[:, None] * np.einsum('fij,fj->fi', L, xi)).T
    return np.fft.irfft(Z * (n_fft / 2.0), n_fft, axis=1)[:, :n_pts]
s = lines_sym(500.0, 0.05, 4096e-6, lateral, np.random.default_rng([0, 123, 2]))
np.set_printoptions(precision=10)
print('sym', s[:, 1000], float(np.abs(s).sum()))
