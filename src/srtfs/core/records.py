"""What a flown chunk of flights hands to the store: events, trajectories, streamed statistics.

Plain numpy containers; the names and units here are the store's dataset names (SPEC §3).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Per-flight scalars, dataset name -> unit. NaN where the event did not happen.
EVENT_UNITS: dict[str, str] = {
    "rail_exit_time_s": "s",
    "rail_exit_speed_mps": "m/s",
    "burnout_time_s": "s",
    "apogee_time_s": "s",
    "apogee_agl_m": "m",
    "apogee_east_m": "m",
    "apogee_north_m": "m",
    "max_speed_mps": "m/s",
    "max_mach": "1",
    "max_acceleration_mps2": "m/s^2",
    "max_dynamic_pressure_pa": "Pa",
    "separation_time_s": "s",
    "ignition_time_s": "s",
    "drogue_time_s": "s",
    "main_time_s": "s",
    "landing_time_s": "s",
    "landing_east_m": "m",
    "landing_north_m": "m",
    "landing_latitude_deg": "deg",
    "landing_longitude_deg": "deg",
    "landing_speed_mps": "m/s",
}
EVENT_NAMES: tuple[str, ...] = tuple(EVENT_UNITS)
MULTI_STAGE_EVENTS = ("separation_time_s", "ignition_time_s")  # absent from stores before them

# Time-history variables, dataset name -> unit (stored float32 for the first K flights).
TRAJECTORY_UNITS: dict[str, str] = {
    "east_m": "m",
    "north_m": "m",
    "altitude_agl_m": "m",
    "speed_mps": "m/s",
    "vertical_speed_mps": "m/s",
    "acceleration_mps2": "m/s^2",
    "mach": "1",
    "pitch_deg": "deg",
    "angle_of_attack_deg": "deg",
    "dynamic_pressure_pa": "Pa",
    "thrust_n": "N",
    "mass_kg": "kg",
}
# a separated body's group sits beside these datasets (/events/<body>/..., /trajectories/<body>/...)
RESERVED_BODY_NAMES = frozenset({"status", "time_s", *EVENT_UNITS, *TRAJECTORY_UNITS})
TRAJECTORY_VARS: tuple[str, ...] = tuple(TRAJECTORY_UNITS)

# The knobs that per-step noise may move: their config paths and the kernel's knob slots, in
# slot order (core/dynamics.py K_THRUST ... K_WIND_DIRECTION index the same order).
NOISE_PATHS: dict[str, str] = {
    "motor.thrust_scale": "thrust_scale",
    "rocket.aerodynamics.cd_scale": "cd_scale",
    "rocket.aerodynamics.cn_scale": "cn_scale",
    "atmosphere.density_scale": "density_scale",
    "atmosphere.temperature_offset": "temperature_offset_k",
    "wind.speed": "wind_speed_mps",
    "wind.direction": "wind_direction_deg",
}
KNOB_SLOTS: tuple[str, ...] = tuple(NOISE_PATHS.values())

# /events/status codes: 0 ok, >0 failure, -1 not flown yet.
STATUS_NOT_FLOWN = -1
STATUS_OK = 0
STATUS_CODES: dict[int, str] = {
    -1: "not flown yet",
    0: "ok",
    1: "non-finite state (NaN or infinity)",
    2: "never left the rail",
    3: "never reached apogee",
    4: "exceeded max_time before landing",
    5: "upper stage not ignited: tilt beyond ignition.max_tilt",
    6: "upper stage not ignited: speed below ignition.min_speed",
    7: "upper stage not ignited: altitude below ignition.min_altitude",
    8: "upper stage ignition failed",
    9: "stages never separated (the stack landed before its separation)",
}


@dataclass
class HistoryAccumulator:
    """Sums over every flight still flying at each output time (streamed; merge by addition).

    Arrays are (V, T) for V = len(TRAJECTORY_VARS) variables on the grid t = j * output_dt.
    """

    count: np.ndarray  # (T,) int64: flights in flight at sample j
    total: np.ndarray  # (V, T) float64: sum of values
    total_sq: np.ndarray  # (V, T) float64: sum of squared values
    minimum: np.ndarray  # (V, T) float64 (+inf where count == 0)
    maximum: np.ndarray  # (V, T) float64 (-inf where count == 0)

    @classmethod
    def empty(cls, samples: int, variables: int = len(TRAJECTORY_VARS)) -> HistoryAccumulator:
        return cls(
            count=np.zeros(samples, np.int64),
            total=np.zeros((variables, samples)),
            total_sq=np.zeros((variables, samples)),
            minimum=np.full((variables, samples), np.inf),
            maximum=np.full((variables, samples), -np.inf),
        )

    @property
    def samples(self) -> int:
        return self.count.shape[0]

    def grown(self, samples: int) -> HistoryAccumulator:
        """A copy extended with empty samples to ``samples`` (never shrinks)."""
        if samples <= self.samples:
            return self
        out = HistoryAccumulator.empty(samples, self.total.shape[0])
        n = self.samples
        out.count[:n], out.total[:, :n], out.total_sq[:, :n] = self.count, self.total, self.total_sq
        out.minimum[:, :n], out.maximum[:, :n] = self.minimum, self.maximum
        return out

    def merge(self, other: HistoryAccumulator) -> HistoryAccumulator:
        """The accumulator of both sets of flights (addition; order fixed by the caller)."""
        a, b = self.grown(other.samples), other.grown(self.samples)
        return HistoryAccumulator(
            count=a.count + b.count,
            total=a.total + b.total,
            total_sq=a.total_sq + b.total_sq,
            minimum=np.minimum(a.minimum, b.minimum),
            maximum=np.maximum(a.maximum, b.maximum),
        )

    def statistics(self) -> dict[str, np.ndarray]:
        """mean, std (ddof=1), min, max, count per sample; NaN where no flight is flying."""
        n = self.count.astype(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = self.total / n
            var = (self.total_sq - self.total * mean) / (n - 1.0)
        var = np.where(var < 0.0, 0.0, var)
        empty = self.count == 0
        std = np.sqrt(var)
        std[:, self.count < 2] = np.nan
        mean[:, empty] = np.nan
        mn = np.where(empty, np.nan, self.minimum)
        mx = np.where(empty, np.nan, self.maximum)
        return {"mean": mean, "std": std, "min": mn, "max": mx, "count": self.count}


@dataclass
class BodyResult:
    """A separated body of a multi-stage flight (a booster): its own events and trajectories,
    for the same flights (and kept rows) as the chunk it belongs to."""

    name: str
    status: np.ndarray  # (n,) int8, the codes of STATUS_CODES
    events: dict[str, np.ndarray]  # EVENT_NAMES -> (n,) float64 (NaN where it did not happen)
    trajectories: dict[str, np.ndarray]  # TRAJECTORY_VARS -> (k, T_b) float32, NaN after landing


@dataclass
class ChunkResult:
    """One chunk of flights, flown: everything the store appends for it."""

    chunk: int  # chunk number (order of the batch)
    flights: np.ndarray  # (n,) int64 flight indices in the batch
    status: np.ndarray  # (n,) int8
    events: dict[str, np.ndarray]  # EVENT_NAMES -> (n,) float64
    params: dict[str, np.ndarray]  # dispersed dotted path -> (n,) float64 (SI)
    output_dt_s: float
    kept_rows: np.ndarray  # (k,) int64 flight indices (< keep_trajectories) with histories here
    trajectories: dict[str, np.ndarray]  # TRAJECTORY_VARS -> (k, T_c) float32, NaN after landing
    history: HistoryAccumulator = field(default_factory=lambda: HistoryAccumulator.empty(0))
    # separated bodies by name (multi-stage flights; the top stage is the chunk's own fields)
    bodies: dict[str, BodyResult] = field(default_factory=dict)

    @property
    def samples(self) -> int:
        if self.trajectories:
            return next(iter(self.trajectories.values())).shape[1]
        return self.history.samples
