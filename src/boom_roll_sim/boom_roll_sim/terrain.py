"""Ground profiles: ISO 8608 random roughness (two tracks, or lines of a 2D isotropic
surface), the ramp, a ditch. Equations and sources: docs/terrain.md."""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from scipy import special

F = npt.NDArray[np.float64]
N0 = 0.1  # cycles/m, ISO 8608 reference spatial frequency
# ISO 8608 class geometric mean Gd(n0), m^3 (waviness w = 2)
ISO_CLASSES = {'A': 16e-6, 'B': 64e-6, 'C': 256e-6, 'D': 1024e-6, 'E': 4096e-6}


def iso8608_tracks(length: float, dx: float, gd0: float, track: float, coherence_n: float,
                   rng: np.random.Generator, n_min: float = 0.01, n_max: float = 10.0
                   ) -> tuple[F, F]:
    """Left and right track profiles (m) at spacing dx over `length` m.

    Each track has the ISO 8608 PSD Gd(n) = gd0 (n/n0)^-2 on [n_min, n_max] cycles/m; the two
    tracks are coherent at long wavelengths (coherence 1/(1+(n/coherence_n)^2)), as a field
    is: only the short-wave part differs between tracks `track` m apart."""
    n_pts = int(math.ceil(length / dx)) + 1
    n_fft = 1 << int(math.ceil(math.log2(max(n_pts, 16))))
    n = np.fft.rfftfreq(n_fft, dx)
    dn = n[1] - n[0]
    band = (n >= n_min) & (n <= n_max)
    gd = np.where(band, gd0 * (np.maximum(n, 1e-9) / N0) ** -2.0, 0.0)
    coh = 1.0 / (1.0 + (n / coherence_n) ** 2)
    amp = np.sqrt(2.0 * gd * dn)  # cosine amplitude per bin

    def realise(a: F) -> F:
        phase = rng.uniform(0.0, 2.0 * np.pi, n.shape)
        return np.fft.irfft(a * np.exp(1j * phase) * (n_fft / 2.0), n_fft)[:n_pts]

    common = realise(amp * np.sqrt(coh))
    left = common + realise(amp * np.sqrt(1.0 - coh))
    right = common + realise(amp * np.sqrt(1.0 - coh))
    return left, right


def iso8608_psd(n: F, gd0: float, waviness: float = 2.0) -> F:
    """ISO 8608 displacement PSD Gd(n) = gd0 (n/n0)^-w (m^3) at spatial frequencies n (1/m)."""
    return gd0 * (np.maximum(np.asarray(n, dtype=float), 1e-12) / N0) ** -waviness


def isotropic_coherence(n: F, distance: float, waviness: float = 2.0) -> F:
    """Coherence (cross-spectrum / auto-spectrum, real) of two parallel lines `distance` m
    apart on a homogeneous isotropic surface whose lines have the PSD c n^-w (Dodds & Robson
    1973; docs/terrain.md (3)):

        rho(n, B) = 2^(1 - w/2) / Gamma(w/2) nu^(w/2) K_{w/2}(nu),   nu = 2 pi n B

    (w = 2: rho = nu K_1(nu)). 1 at n B -> 0, falling to 0 for n B >> 1."""
    n = np.asarray(n, dtype=float)
    if distance == 0.0:
        return np.ones_like(n)
    nu = 2.0 * math.pi * np.abs(n) * abs(distance)
    h = 0.5 * waviness
    with np.errstate(invalid='ignore', over='ignore'):
        rho = 2.0 ** (1.0 - h) / special.gamma(h) * nu ** h * special.kv(h, nu)
    return np.where(nu < 1e-12, 1.0, np.nan_to_num(rho, nan=0.0, posinf=1.0))


def surface_lines(length: float, dx: float, gd0: float, lateral: Sequence[float],
                  rng: np.random.Generator, n_min: float = 0.01, n_max: float = 10.0,
                  waviness: float = 2.0) -> F:
    """Ground profiles (n_lines, n_pts) along x at spacing dx over `length` m, one per lateral
    position (m), drawn jointly from a homogeneous isotropic Gaussian surface: every line has
    the ISO 8608 PSD gd0 (n/n0)^-w on [n_min, n_max] cycles/m, and lines i, j have the
    cross-spectrum Gd(n) rho(n, |y_i - y_j|) (isotropic_coherence).

    Spectral synthesis per frequency bin: Z(n) = amp(n) L(n) xi(n), xi complex standard
    normal per line, L L^T = C(n) = [rho(n, |y_i - y_j|)] (the symmetric square root from the
    eigendecomposition, so coincident or nearly coincident lines are fine), then an inverse
    real FFT per line."""
    y = np.asarray(lateral, dtype=float)
    k = y.size
    n_pts = int(math.ceil(length / dx)) + 1
    n_fft = 1 << int(math.ceil(math.log2(max(n_pts, 16))))
    n = np.fft.rfftfreq(n_fft, dx)
    dn = n[1] - n[0]
    band = (n >= n_min) & (n <= n_max)
    nb = n[band]
    amp = np.sqrt(2.0 * iso8608_psd(nb, gd0, waviness) * dn)  # cosine amplitude per bin
    dist = np.abs(y[:, None] - y[None, :])
    C = np.empty((nb.size, k, k))
    for i in range(k):
        for j in range(i, k):
            C[:, i, j] = C[:, j, i] = isotropic_coherence(nb, float(dist[i, j]), waviness)
    lam, V = np.linalg.eigh(C)
    L = V * np.sqrt(np.clip(lam, 0.0, None))[:, None, :]
    xi = (rng.standard_normal((nb.size, k)) + 1j * rng.standard_normal((nb.size, k))) / math.sqrt(2.0)
    Z = np.zeros((k, n.size), dtype=complex)
    Z[:, band] = (amp[:, None] * np.einsum('fij,fj->fi', L, xi)).T
    return np.fft.irfft(Z * (n_fft / 2.0), n_fft, axis=1)[:, :n_pts]


def ramp_profile(x: F, height: float, slope_deg: float, flat: float) -> F:
    """Up at slope_deg to `height`, `flat` m level, down again; 0 elsewhere (x from the foot)."""
    run = height / math.tan(math.radians(slope_deg))
    up = np.clip(x / run, 0.0, 1.0)
    down = np.clip((x - run - flat) / run, 0.0, 1.0)
    return height * (up - down)


def ditch_profile(x: F, start: float, width: float, depth: float) -> F:
    """A cosine-shaped waterway of `depth` m and `width` m (along x) starting at `start`."""
    u = np.clip((x - start) / width, 0.0, 1.0)
    return -depth * 0.5 * (1.0 - np.cos(2.0 * np.pi * u))
