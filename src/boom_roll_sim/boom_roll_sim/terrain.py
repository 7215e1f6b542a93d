"""Ground profiles along the wheel tracks: ISO 8608 random roughness, the ramp, a ditch."""
from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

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
