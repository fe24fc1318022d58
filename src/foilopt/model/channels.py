"""The two actuated degrees of freedom, heave and pitch: one record each.

Everything that differs between the channels (trajectory column names, limit keys, units,
the reference motion's scales and peak) lives here, so no other module spells
``f"{channel}_accel"`` or keeps a dict per channel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from foilopt.model.kinematics import Mode, Reference

ChannelName = Literal["heave", "pitch"]


@dataclass(frozen=True)
class Channel:
    """One actuated degree of freedom.

    Attributes
    ----------
    name : {"heave", "pitch"}
        The channel.
    position, rate, accel : str
        Its trajectory columns (``h, hdot, hddot`` or ``theta, thetadot, thetaddot``).
    units : tuple of str
        SI units of position, rate and acceleration.
    """

    name: ChannelName
    position: str
    rate: str
    accel: str
    units: tuple[str, str, str]

    @property
    def keys(self) -> tuple[str, str, str]:
        """Trajectory columns of position, rate and acceleration."""
        return self.position, self.rate, self.accel

    @property
    def accel_limit(self) -> str:
        """Name of its acceleration limit (``heave_accel`` or ``pitch_accel``)."""
        return f"{self.name}_accel"

    @property
    def rate_limit(self) -> str:
        """Name of its rate limit (``heave_rate`` or ``pitch_rate``)."""
        return f"{self.name}_rate"

    @property
    def jerk(self) -> str:
        """Its jerk column (``hdddot`` or ``thetadddot``)."""
        return f"{self.position}dddot"

    @property
    def jerk_limit(self) -> str:
        """Name of its jerk limit (``heave_jerk`` or ``pitch_jerk``)."""
        return f"{self.name}_jerk"

    @property
    def jerk_unit(self) -> str:
        return self.units[2].replace("^2", "^3")

    @property
    def position_limit(self) -> str:
        """Name of its position limit in SI (``heave_amplitude`` in m, ``pitch_amplitude`` in rad)."""
        return f"{self.name}_amplitude"

    @property
    def position_key(self) -> str:
        """The problem file's key of that limit (``heave_stroke`` in m, ``pitch_amplitude_deg``)."""
        return "heave_stroke" if self.name == "heave" else "pitch_amplitude_deg"

    @property
    def ratio_key(self) -> str:
        """Name of its acceleration limit relative to the reference motion's peak."""
        return f"{self.name}_accel_ratio"

    @property
    def accel_unit(self) -> str:
        return self.units[2]

    def scales(self, ref: Reference) -> tuple[float, float, float]:
        """Position, rate and acceleration scales of the reference motion (SI): the NLP's units.

        The pitch scale is max(theta0, alpha_max), so that it stays O(1) where theta0 -> 0.
        """
        w = ref.omega
        amplitude = ref.h0 if self.name == "heave" else max(ref.theta0, ref.alpha_max)
        return amplitude, amplitude * w, amplitude * w**2

    def reference_peak(self, ref: Reference) -> float:
        """Peak acceleration of the reference harmonic motion: h0 omega^2 (m/s^2) or theta0 omega^2 (rad/s^2)."""
        return ref.heave_accel if self.name == "heave" else ref.pitch_accel

    def reference_motion(self, ref: Reference, tau):
        """Position, rate and acceleration of the reference harmonic motion at phases ``tau`` (SI)."""
        return ref.heave(tau) if self.name == "heave" else ref.pitch(tau)


HEAVE = Channel("heave", "h", "hdot", "hddot", ("m", "m/s", "m/s^2"))
PITCH = Channel("pitch", "theta", "thetadot", "thetaddot", ("rad", "rad/s", "rad/s^2"))
CHANNELS: dict[str, Channel] = {"heave": HEAVE, "pitch": PITCH}


def channel(name: str) -> Channel:
    """The channel called ``name`` ("heave" or "pitch")."""
    try:
        return CHANNELS[name]
    except KeyError:
        raise ValueError(f"channel must be 'heave' or 'pitch', got {name!r}") from None


def free_channels(mode: Mode | str) -> tuple[Channel, ...]:
    """The channels a kinematic mode leaves to the optimiser (the others are prescribed harmonic)."""
    return {"pitch-harmonic": (HEAVE,), "heave-harmonic": (PITCH,), "free": (HEAVE, PITCH)}[mode]


def prescribed_channel(mode: Mode | str) -> Channel | None:
    """The channel a kinematic mode prescribes (None in ``free`` mode)."""
    return {"pitch-harmonic": PITCH, "heave-harmonic": HEAVE, "free": None}[mode]


def default_channel(mode: Mode | str) -> Channel:
    """The limit a front sweeps by default: pitch in heave-harmonic mode, else heave."""
    return PITCH if mode == "heave-harmonic" else HEAVE
