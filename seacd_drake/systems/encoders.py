"""`QuantizedEncoder`: an incremental encoder as the controller reads it.

An incremental encoder counts whole lines: the reading is a multiple of the
resolution and it changes only when the shaft passes a line. Where the
lines sit relative to the starting position (the *phase*, a fraction of one
line) is unknown and differs from run to run; the count starts at zero::

    reading = res * (floor((angle + noise_k) / res + phase) - floor(phase))

``noise_k`` is an optional seeded Gaussian per sample (electrical noise,
mechanical play of the encoder disc); ``k`` is the index of the sample time
on the ``sample_period`` grid, so the same tick always sees the same noise.

The encoder is stateless: the 5 ms controllers (PID, damper logic) and the
sample recorder read it at their ticks, which *is* the sampling, with no
extra latency (a stateful sampler at the same instant would hand them the
previous tick's value: Drake computes all unrestricted updates of one
instant from the same state). The reading is piecewise constant in the
angle, so nothing continuous may consume it.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem


def quantize(angle: float, resolution: float, phase: float = 0.0) -> float:
    """The count, as an angle, of an encoder that started at 0 with ``phase``."""
    return resolution * (math.floor(angle / resolution + phase) - math.floor(phase))


class QuantizedEncoder(LeafSystem):
    """Input ``angle`` (rad), output ``reading`` (rad, quantized; module doc)."""

    def __init__(
        self,
        resolution: float,
        sample_period: float,
        phase: float = 0.5,
        noise_std: float = 0.0,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if not (math.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution = {resolution} is out of range: accepted > 0 rad")
        if not (math.isfinite(sample_period) and sample_period > 0):
            raise ValueError(f"sample_period = {sample_period} is out of range: accepted > 0 s")
        if not (0.0 <= phase < 1.0):
            raise ValueError(f"phase = {phase} is out of range: accepted 0 to < 1 line")
        if not (math.isfinite(noise_std) and noise_std >= 0):
            raise ValueError(f"noise_std = {noise_std} is out of range: accepted >= 0 rad")
        self.resolution = float(resolution)
        self.sample_period = float(sample_period)
        self.phase = float(phase)
        self.noise_std = float(noise_std)
        self._rng = np.random.default_rng(seed)
        self._noise = np.zeros(0)
        self._angle_port = self.DeclareVectorInputPort("angle", BasicVector(1))
        self._reading_port = self.DeclareVectorOutputPort(
            "reading", BasicVector(1), self._calc_reading
        )

    def get_angle_input_port(self):
        return self._angle_port

    def get_reading_output_port(self):
        return self._reading_port

    def noise(self, k: int) -> float:
        """Noise of sample ``k`` (rad); one seeded stream, drawn in order."""
        if self.noise_std == 0.0 or k < 0:
            return 0.0
        if k >= self._noise.size:
            more = max(1024, k + 1 - self._noise.size)
            self._noise = np.append(self._noise, self._rng.normal(0.0, self.noise_std, more))
        return float(self._noise[k])

    def read(self, angle: float, t: float) -> float:
        """The reading for a true ``angle`` at time ``t``."""
        k = int(round(t / self.sample_period))
        return quantize(angle + self.noise(k), self.resolution, self.phase)

    def _calc_reading(self, context: Context, output) -> None:
        output.SetAtIndex(0, self.read(self._angle_port.Eval(context)[0], context.get_time()))
