"""Excitation for identification (``foma identify --design-input``): a command that keeps the link sliding.

On a rig with dry link friction, backlash and encoders in the loop, the response to a step or a dwell
is chaotic at the scale of one encoder count: where the link sticks, a 1 % change of friction or
stiffness moves the column by tens of mrad later on, so no least-squares fit converges on it. The
designed command therefore avoids dwells and frequent reversals: a slow, large sine (the link slides in
one direction for half a period; friction sets the lag, the stiffness the column-to-wheel twist) plus
a small chirp whose speed stays below a quarter of the sine's (it adds no reversals) and sweeps the
road-wheel mode (5.7 Hz on the paper's linkage: the stiffness and the dead time set its phase), with a
0.5 s fade-in. Amplitude and rate are bounded by the rig's limits (:data:`MAX_COMMAND_RAD`,
:data:`MAX_RATE_RAD_S`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: largest command [rad]: 9 deg, the paper's largest step test (section 4.2)
MAX_COMMAND_RAD = math.radians(9.0)
#: largest command rate [rad/s]: 12 deg/s, under the paper steering's unloaded slew of 13.5 deg/s
#: (README, foma actuator), so the loop stays off the voltage rail
MAX_RATE_RAD_S = math.radians(12.0)
#: chirp speed over the sine's speed: below 1 the chirp adds no reversal
DITHER_SPEED_RATIO = 0.25
CHIRP_F0_HZ, CHIRP_F1_HZ = 2.0, 8.0


@dataclass(frozen=True)
class ExcitationDesign:
    """A slow sine plus a linear chirp from :data:`CHIRP_F0_HZ` to :data:`CHIRP_F1_HZ` over the duration."""

    duration_s: float
    sine_amplitude_rad: float
    sine_freq_hz: float

    @property
    def chirp_amplitude_rad(self) -> float:
        """Chirp amplitude [rad]: its peak speed at the top frequency is a fraction of the sine's."""
        return DITHER_SPEED_RATIO * self.sine_amplitude_rad * self.sine_freq_hz / CHIRP_F1_HZ

    def command(self, dt_s: float) -> np.ndarray:
        """Wheel-angle command [rad] on the controller grid ``k dt_s``."""
        t = np.arange(round(self.duration_s / dt_s)) * dt_s
        rate = (CHIRP_F1_HZ - CHIRP_F0_HZ) / self.duration_s
        chirp = np.sin(2.0 * math.pi * (CHIRP_F0_HZ * t + 0.5 * rate * t**2))
        signal = self.sine_amplitude_rad * np.sin(2.0 * math.pi * self.sine_freq_hz * t) \
            + self.chirp_amplitude_rad * chirp
        return signal

    def as_dict(self) -> dict:
        return {"duration_s": self.duration_s, "sine_amplitude_rad": self.sine_amplitude_rad,
                "sine_freq_hz": self.sine_freq_hz, "chirp_amplitude_rad": self.chirp_amplitude_rad,
                "chirp_f0_hz": CHIRP_F0_HZ, "chirp_f1_hz": CHIRP_F1_HZ}


def candidate_designs(duration_s: float) -> list[ExcitationDesign]:
    """Designs within the limits: sine amplitudes of 4.5-8 deg, each at the rate limit's frequency (at most
    0.5 Hz, at least two periods)."""
    designs = []
    for amplitude_deg in (4.5, 6.0, 8.0):
        amplitude = min(math.radians(amplitude_deg), MAX_COMMAND_RAD / (1.0 + DITHER_SPEED_RATIO))
        freq = min(0.5, MAX_RATE_RAD_S / (2.0 * math.pi * amplitude * (1.0 + DITHER_SPEED_RATIO)))
        freq = max(freq, 2.0 / duration_s)
        designs.append(ExcitationDesign(duration_s, amplitude, freq))
    return designs
