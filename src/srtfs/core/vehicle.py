"""The numbers a batch of flights is flown with: shared tables and per-flight parameter arrays.

``Vehicle`` holds what every flight of a batch shares (thrust curve, aero tables, wind table,
recovery triggers); ``FlightParams`` holds one value per flight for everything that may be
dispersed. ``FlightParams.take(idx)`` gives the parameters of a subset of flights. The engine
packs them into the kernel's arrays (``FLIGHT_DTYPE`` records, device and layer tables).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from srtfs.core.atmosphere import Layers


@dataclass(frozen=True)
class Vehicle:
    """Tables shared by every flight of a batch (1-D or (M, A) arrays)."""

    motor_time_s: np.ndarray  # (P,) nominal thrust curve, starting at 0
    motor_thrust_n: np.ndarray  # (P,)
    motor_cum_impulse_ns: np.ndarray  # (P,) delivered impulse, 0 .. total
    motor_kind: str  # "solid" | "hybrid"
    aero_mach: np.ndarray  # (M,)
    aero_alpha_deg: np.ndarray  # (A,)
    cd_power_off: np.ndarray  # (M, A)
    cd_power_on: np.ndarray  # (M, A)
    cn_alpha_per_rad: np.ndarray  # (M, A)
    cp_m: np.ndarray  # (M, A)
    damping: tuple[np.ndarray, np.ndarray, np.ndarray] | None  # (c0, c1, c2) vs Mach, or None
    wind_profile: str  # constant | power_law | log_law | table
    wind_table: np.ndarray | None  # (3, P) height_m, speed_mps, direction_deg (+ turbulence_intensity)
    device_names: tuple[str, ...] = ()
    device_triggers: tuple[str, ...] = ()  # one of phases.TRIGGERS per device
    device_cd_areas_m2: tuple[float, ...] = ()  # nominal Cd·A per device (which one is the main)
    # hybrid: mass-flow tables (time_s, kg/s) and their cumulative integrals (kg)
    oxidizer_flow: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    fuel_flow: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    # per-flight weather: K tables (K, 4, P) as ``wind_table``; flight i flies wind_table_index[i]
    wind_tables: np.ndarray | None = None

    @property
    def burn_time_s(self) -> float:
        return float(self.motor_time_s[-1])

    @property
    def total_impulse_ns(self) -> float:
        return float(self.motor_cum_impulse_ns[-1])


@dataclass(frozen=True)
class FlightParams:
    """One value per flight (shape (N,), or (D, N) for recovery devices; SI, angles in rad)."""

    ref_area_m2: np.ndarray
    dry_mass_kg: np.ndarray
    dry_cg_m: np.ndarray
    dry_inertia_kgm2: np.ndarray
    propellant_mass_kg: np.ndarray  # solid grain (0 for a hybrid)
    propellant_cg_m: np.ndarray
    grain_radius_m: np.ndarray
    grain_length_m: np.ndarray
    oxidizer_mass_kg: np.ndarray  # hybrid (0 for a solid)
    oxidizer_cg_m: np.ndarray
    fuel_mass_kg: np.ndarray
    fuel_cg_m: np.ndarray
    nozzle_x_m: np.ndarray
    thrust_scale: np.ndarray
    burn_time_scale: np.ndarray
    cd_scale: np.ndarray
    cn_scale: np.ndarray
    density_scale: np.ndarray
    temperature_offset_k: np.ndarray
    rail_length_m: np.ndarray
    elevation_rad: np.ndarray
    azimuth_rad: np.ndarray
    latitude_deg: np.ndarray
    site_elevation_m: np.ndarray
    layers: Layers
    mixing_ratio: np.ndarray
    wind_speed_mps: np.ndarray
    wind_direction_deg: np.ndarray
    wind_reference_height_m: np.ndarray
    wind_exponent: np.ndarray
    wind_roughness_m: np.ndarray
    turbulence_intensity: np.ndarray
    cd_area_m2: np.ndarray  # (D, N)
    deploy_delay_s: np.ndarray  # (D, N)
    deploy_altitude_m: np.ndarray  # (D, N)
    deploy_time_s: np.ndarray  # (D, N)
    inflation_time_s: np.ndarray  # (D, N)
    device_failed: np.ndarray  # (D, N) 1 where the device fails (never opens), else 0
    wind_table_index: np.ndarray  # (N,) which of Vehicle.wind_tables a flight flies (0: the only one)
    # a segment of a multi-stage path (defaults: a one-stage flight): the vehicle configuration
    # it flies, how it ends (separation), how its motor starts (ignition) and whether it is a
    # separated body flown as a point mass (a tumbling booster)
    config_index: np.ndarray
    separation_trigger: np.ndarray  # phases.SEP_* code (-1: none)
    separation_delay_s: np.ndarray
    separation_time_s: np.ndarray
    separation_altitude_m: np.ndarray
    ignition_delay_s: np.ndarray  # after the separation that starts the segment
    ignition_time_s: np.ndarray  # NaN: use the delay
    ignition_max_tilt_rad: np.ndarray
    ignition_min_speed_mps: np.ndarray
    ignition_min_altitude_m: np.ndarray
    ignition_failed: np.ndarray  # 1: the drawn outcome is a failed ignition
    point_mass: np.ndarray  # 1: a separated lower stage, flown as a point mass
    tumble_cd_area_m2: np.ndarray  # its drag area while no recovery device is open (tumble_cd_area)

    @property
    def size(self) -> int:
        return int(self.dry_mass_kg.shape[-1])

    def take(self, idx: np.ndarray) -> FlightParams:
        """The parameters of the flights ``idx`` (an index array into the last axis)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.take(idx) if isinstance(v, Layers) else v[..., idx]
        return FlightParams(**out)

    def with_values(self, **values: np.ndarray) -> FlightParams:
        return replace(self, **values)


DEVICE_ARRAYS = ("cd_area_m2", "deploy_delay_s", "deploy_altitude_m", "deploy_time_s", "inflation_time_s",
                 "device_failed")
SCALAR_FIELDS = tuple(f.name for f in fields(FlightParams) if f.name not in DEVICE_ARRAYS + ("layers",))
# The kernel's per-flight record: every scalar field, whether it has gusts, the flight's key and
# the key its gust series is drawn from (the flight's own, but for a Sobol design's ``gusts`` column).
FLIGHT_DTYPE = np.dtype([(name, np.float64) for name in SCALAR_FIELDS]
                        + [("gusts", np.float64), ("n_segments", np.float64), ("key", np.uint64),
                           ("gust_key", np.uint64)])


_DEFAULTS = {  # fields a caller may leave out
    "device_failed": lambda values: np.zeros_like(np.asarray(values["cd_area_m2"], dtype=float)),
    "wind_table_index": lambda values: 0.0,
    "config_index": lambda values: 0.0,
    "separation_trigger": lambda values: -1.0,
    "separation_delay_s": lambda values: 0.0,
    "separation_time_s": lambda values: np.nan,
    "separation_altitude_m": lambda values: np.nan,
    "ignition_delay_s": lambda values: 0.0,
    "ignition_time_s": lambda values: np.nan,
    "ignition_max_tilt_rad": lambda values: np.pi,
    "ignition_min_speed_mps": lambda values: 0.0,
    "ignition_min_altitude_m": lambda values: -np.inf,
    "ignition_failed": lambda values: 0.0,
    "point_mass": lambda values: 0.0,
    "tumble_cd_area_m2": lambda values: 0.0,
}


def broadcast_params(n: int, **values) -> FlightParams:
    """Build ``FlightParams`` from scalars or arrays, broadcasting every per-flight field to (N,)."""
    out = {}
    for f in fields(FlightParams):
        v = values.get(f.name, _DEFAULTS.get(f.name, lambda values: None)(values))
        if v is None:
            raise KeyError(f.name)
        if isinstance(v, Layers):
            out[f.name] = v
        elif f.name in DEVICE_ARRAYS:
            a = np.asarray(v, dtype=float)
            a = a[:, None] if a.ndim == 1 else a
            out[f.name] = np.broadcast_to(a, (a.shape[0], n)).copy()
        else:
            out[f.name] = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
    return FlightParams(**out)
