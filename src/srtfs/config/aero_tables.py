"""Resolved aerodynamics: whatever form the config gives, one set of (Mach, alpha) tables."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.config.messages import naming
from srtfs.errors import ConfigError

# Barrowman / drag build-up Mach grid: fine through the transonic region, coarser beyond.
BARROWMAN_MACH = np.unique(
    np.concatenate([np.arange(0.0, 1.5, 0.01), np.arange(1.5, 5.0001, 0.05)])
)
MIN_MACH = 0.01  # the build-up needs a Reynolds number > 0; M = 0 takes the M = 0.01 values
# Valid range and plausibility bound of each table's values (SPEC §7: zero drag is legal).
TABLE_BOUNDS = {"cd_power_off": ("CD", 0.0, 50.0), "cd_power_on": ("CD", 0.0, 50.0),
                "cn_alpha": ("CN_alpha", -1e3, 1e3), "cp": ("CP", -1e3, 1e3)}


@dataclass(frozen=True)
class AeroTables:
    mach: np.ndarray  # (M,)
    alpha_deg: np.ndarray  # (A,), A = 1 when the data has no alpha axis
    cd_power_off: np.ndarray  # (M, A)
    cd_power_on: np.ndarray  # (M, A)
    cn_alpha_per_rad: np.ndarray  # (M, A)
    cp_m: np.ndarray  # (M, A), from the nose tip
    damping: tuple[np.ndarray, np.ndarray, np.ndarray] | None  # (c0, c1, c2) each (M,)
    source: str


def airframe_from_config(rocket):
    """The config geometry as ``srtfs.core.barrowman.Airframe`` (diameters from rocket.diameter)."""
    from srtfs.core.barrowman import Airframe, Boattail, Fins, Nose

    geo, d = rocket.geometry, rocket.diameter
    nose = Nose(geo.nose.shape, geo.nose.length, d, geo.nose.shape_parameter)
    fins = None
    if geo.fins is not None:
        f = geo.fins
        fins = Fins(f.count, f.root_chord, f.tip_chord, f.span, f.sweep, f.position, f.thickness, d)
    tail = None
    if geo.boattail is not None:
        b = geo.boattail
        tail = Boattail(b.length, d, b.aft_diameter, b.position)
    return Airframe(d, rocket.length, nose, fins, tail, geo.roughness)


def _table(spec, key: str, file: str | None) -> tuple[np.ndarray, np.ndarray]:
    from srtfs.formats import read_table_csv, table_from_inline

    bounds = TABLE_BOUNDS.get(key.rsplit(".", 1)[-1], (None, None, None))
    if isinstance(spec, str):
        return read_table_csv(spec, *bounds, x_name="Mach")
    try:
        return table_from_inline(spec, key, *bounds, x_name="Mach")
    except ConfigError as exc:
        raise ConfigError(file, exc.key, exc.message) from None


def _on_grid(x: np.ndarray, y: np.ndarray, mach: np.ndarray) -> np.ndarray:
    return np.interp(mach, x, y)[:, None]


def _resample(table: np.ndarray, from_mach: np.ndarray, mach: np.ndarray) -> np.ndarray:
    return np.stack(
        [np.interp(mach, from_mach, table[:, j]) for j in range(table.shape[1])], axis=1
    )


def _given_tables(aero, key: str, file: str | None) -> tuple[dict, list[str]]:
    tables, sources = {}, []
    for name in ("cd_power_off", "cd_power_on", "cn_alpha", "cp"):
        spec = getattr(aero, name)
        if spec is not None:
            tables[name] = naming(f"{key}.{name}", file, _table, spec, f"{key}.{name}", file)
            sources.append(spec if isinstance(spec, str) else f"inline {name}")
    return tables, sources


def drag_is_built_up(rocket) -> bool:
    """Whether the drag comes from the build-up of ``rocket.geometry`` (barrowman: true, no CD
    given otherwise)."""
    aero = rocket.aerodynamics
    return rocket.geometry is not None and aero.barrowman and not aero.has_cd_source()


def _uses_barrowman(rocket, tables: dict, ras) -> tuple[bool, bool]:
    """(normal force from Barrowman, drag from the build-up)."""
    aero, geometry = rocket.aerodynamics, rocket.geometry is not None
    normal = geometry and (
        aero.barrowman or not (ras is not None or {"cn_alpha", "cp"} <= set(tables))
    )
    return normal, drag_is_built_up(rocket)


def unused_drag_notes(rocket, prefix: str = "") -> list[str]:
    """The note for a written ``rocket.geometry.roughness`` when the drag does not come from
    the build-up, its only reader: the constant cd, the CD tables or the RASAero export replace
    it. ``prefix``: the stage's ("stages.<name>."), "" for a one-stage config. (``fins.thickness``
    and ``motor.diameter`` are read by the build-up alone too, but the one is required and the
    other describes the motor: not noted.)"""
    geometry, aero, key = rocket.geometry, rocket.aerodynamics, f"{prefix}rocket.aerodynamics"
    if geometry is None or "roughness" not in geometry.written or drag_is_built_up(rocket):
        return []
    tables = [name for name in ("cd_power_off", "cd_power_on") if getattr(aero, name) is not None]
    if aero.cd is not None:
        sources = [f"the constant cd ({key}.cd)"]
    else:
        sources = [f"the CD table{'s' * (len(tables) > 1)} ({key}.{', '.join(tables)})"] * bool(tables)
        sources += [f"the RASAero export's CD ({key}.rasaero)"] * (aero.rasaero is not None)
    if not sources:
        return []
    verb = "replace" if len(tables) > 1 or len(sources) > 1 else "replaces"
    return [f"{prefix}rocket.geometry.roughness unused: {' and '.join(sources)} {verb} the drag "
            "build-up, which alone reads it"]


def _from_data(tables: dict, ras, mach: np.ndarray, shape) -> dict[str, np.ndarray]:
    out = {}
    for name, field in (
        ("cd_power_off", "cd_power_off"),
        ("cd_power_on", "cd_power_on"),
        ("cn_alpha", "cn_alpha_per_rad"),
        ("cp", "cp_m"),
    ):
        if name in tables:
            out[field] = np.broadcast_to(_on_grid(*tables[name], mach), shape).copy()
        elif ras is not None:
            out[field] = _resample(getattr(ras, field), ras.mach, mach)
    if "cd_power_on" not in out and "cd_power_off" in out:
        out["cd_power_on"] = out["cd_power_off"].copy()
    return out


def _barrowman(rocket, mach, shape, out: dict, normal: bool, drag: bool, **drag_kwargs):
    """Fill CN_alpha/CP and CD from the geometry where asked; return the damping sums."""
    from srtfs.core.barrowman import damping_moments, drag_buildup, normal_force

    airframe = airframe_from_config(rocket)
    safe_mach = np.maximum(mach, MIN_MACH)
    nf = normal_force(airframe, safe_mach)

    def column(values) -> np.ndarray:
        return np.broadcast_to(np.asarray(values, float)[:, None], shape).copy()

    if normal:
        out["cn_alpha_per_rad"], out["cp_m"] = column(nf.cn_alpha_per_rad), column(nf.cp_m)
    if drag:
        kwargs = {k: v for k, v in drag_kwargs.items() if v is not None}
        cd_off, cd_on = drag_buildup(airframe, safe_mach, **kwargs)
        out["cd_power_off"], out["cd_power_on"] = column(cd_off), column(cd_on)
    return tuple(np.asarray(c, dtype=float).copy() for c in damping_moments(nf.components))


def build_aero_tables(
    rocket,
    base_dir: str | Path | None = None,
    nozzle_diameter_m: float = 0.0,
    file: str | None = None,
    speed_of_sound_mps: float | None = None,
    kinematic_viscosity_m2ps: float | None = None,
) -> AeroTables:
    """AeroTables from rasaero, CSV/inline tables, a constant cd, or Barrowman + drag build-up.

    Per quantity: a constant cd or explicit tables first, then the RASAero export, then
    Barrowman / the drag build-up from ``rocket.geometry`` (paths are taken against
    ``base_dir`` when relative; ``file`` names the config in errors).
    """
    aero, key = rocket.aerodynamics, "rocket.aerodynamics"
    if base_dir is not None:
        rocket = _with_base(rocket, Path(base_dir))
        aero = rocket.aerodynamics
    tables, sources = _given_tables(aero, key, file)
    ras = None
    if aero.rasaero is not None:
        from srtfs.formats import read_rasaero

        ras = naming(f"{key}.rasaero", file, read_rasaero, aero.rasaero)  # (its own key named)
        sources.insert(0, aero.rasaero)
    normal, drag = _uses_barrowman(rocket, tables, ras)
    if not (normal or ras is not None or {"cn_alpha", "cp"} <= set(tables)):
        raise ConfigError(
            file,
            key,
            "needs cn_alpha and cp tables, a rasaero export, "
            "or barrowman: true with rocket.geometry",
        )
    grids = [x for x, _ in tables.values()] + ([ras.mach] if ras is not None else [])
    if normal or drag or not grids:
        grids.append(BARROWMAN_MACH)
    mach = np.unique(np.concatenate(grids))
    alpha = np.asarray(ras.alpha_deg, dtype=float) if ras is not None else np.zeros(1)
    shape = (mach.size, alpha.size)
    out = _from_data(tables, ras, mach, shape)
    if aero.cd is not None:
        out["cd_power_off"], out["cd_power_on"] = np.full(shape, aero.cd), np.full(shape, aero.cd)
        sources.append(f"constant cd {aero.cd:g}")
    damping = None
    if rocket.geometry is not None:
        damping = _barrowman(
            rocket,
            mach,
            shape,
            out,
            normal,
            drag,
            nozzle_diameter_m=nozzle_diameter_m,
            speed_of_sound_mps=speed_of_sound_mps,
            kinematic_viscosity_m2ps=kinematic_viscosity_m2ps,
        )
        sources += ["Barrowman (rocket.geometry)"] * normal + [
            "drag build-up (rocket.geometry)"
        ] * drag
    if "cd_power_off" not in out:
        raise ConfigError(
            file,
            key,
            "needs a drag coefficient: a rasaero export, cd_power_off "
            "tables, a constant cd, or barrowman: true with rocket.geometry",
        )
    return AeroTables(mach=mach, alpha_deg=alpha, damping=damping, source="; ".join(sources), **out)


def _with_base(rocket, base: Path):
    """A copy of ``rocket`` whose relative aerodynamics paths are taken against ``base``."""
    aero = rocket.aerodynamics
    update = {
        name: str(base / value)
        for name in ("rasaero", "cd_power_off", "cd_power_on", "cn_alpha", "cp")
        if isinstance(value := getattr(aero, name), str) and not Path(value).is_absolute()
    }
    if not update:
        return rocket
    return rocket.model_copy(update={"aerodynamics": aero.model_copy(update=update)})
