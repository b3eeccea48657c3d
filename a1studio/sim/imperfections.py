"""What lies between the simulated A1's true state and what its controller sees and commands.

- `ImuErrors`: white noise on the gyro [rad/s] and accelerometer [m/s^2]
  (body frame), plus a bias on each that random-walks: every tick of dt
  seconds it moves by sigma * sqrt(dt) * N(0, 1), so after t seconds its
  standard deviation is sigma * sqrt(t). The bias starts at zero on reset.
- `CommandDelay`: the motors apply the command sent `latency` ticks ago (a
  delay line of whole ticks; the motor law itself always uses the current
  joint state, as on the robot's motor boards).

One random generator (seeded per reset) feeds every draw, so a seed fixes
the run. With zero bias drift no draws are spent on it, so worlds without
drift draw exactly the sequence the simulation drew before drift existed.
"""

from __future__ import annotations

import collections
import math

import numpy as np

from a1studio.robot import JointCommand


class ImuErrors:
    """Noise and drifting bias of the gyro and accelerometer."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.gyro_bias_radps = np.zeros(3)
        self.acc_bias_mps2 = np.zeros(3)

    def drift(self, dt_s: float, gyro_walk: float, acc_walk: float) -> None:
        """Advance the biases by one tick of `dt_s` [s]; walks in unit/sqrt(s)."""
        if gyro_walk > 0.0:
            self.gyro_bias_radps += gyro_walk * math.sqrt(dt_s) * self.rng.standard_normal(3)
        if acc_walk > 0.0:
            self.acc_bias_mps2 += acc_walk * math.sqrt(dt_s) * self.rng.standard_normal(3)

    def gyro(self, true_radps: np.ndarray, noise_radps: float) -> np.ndarray:
        """What the gyro reads [rad/s]: the true rate, the bias and white noise of `noise_radps`."""
        return true_radps + self.gyro_bias_radps + noise_radps * self.rng.standard_normal(3)

    def accelerometer(self, true_mps2: np.ndarray, noise_mps2: float) -> np.ndarray:
        """What the accelerometer reads [m/s^2]: the true value, the bias and white noise of `noise_mps2`."""
        return true_mps2 + self.acc_bias_mps2 + noise_mps2 * self.rng.standard_normal(3)


def _copy(cmd: JointCommand) -> JointCommand:
    return JointCommand(
        cmd.q_des_rad.copy(),
        cmd.dq_des_radps.copy(),
        cmd.kp_nm_per_rad.copy(),
        cmd.kd_nms_per_rad.copy(),
        cmd.tau_ff_nm.copy(),
    )


class CommandDelay:
    """A delay line of whole ticks: `push` the command sent now, get the one the motors apply now."""

    def __init__(self, latency_ticks: int, initial: JointCommand):
        self.latency_ticks = int(latency_ticks)
        self._line: collections.deque[JointCommand] = collections.deque(
            [_copy(initial) for _ in range(self.latency_ticks)], maxlen=self.latency_ticks + 1
        )

    def push(self, cmd: JointCommand) -> JointCommand:
        """Send `cmd` now; returns the command the motors apply this tick (sent `latency_ticks` ago)."""
        if self.latency_ticks == 0:
            return cmd
        self._line.append(_copy(cmd))  # copied: a sender may reuse its arrays
        return self._line.popleft()
