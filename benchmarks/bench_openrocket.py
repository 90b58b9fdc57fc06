"""`srtfs import` against OpenRocket on its own example designs (../shared/data/openrocket).

For every stored simulation of every one-stage example: import with that simulation's
conditions and motor configuration (motor rebuilt from its Thrust series), compare the liftoff
mass and CG with OpenRocket's values at t = 0, fly one flight with the drag build-up (and one
with OpenRocket's own CD, ``--drag-from-simulation``) and compare the apogee with OpenRocket's
``maxaltitude``. Writes ``benchmarks/results/openrocket.json``; docs/import.md quotes it.

    .venv/bin/python benchmarks/bench_openrocket.py
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = HERE.parent.parent / "shared" / "data" / "openrocket"
TARGETS = {"mass": 0.01, "cg": 0.01, "apogee": 0.05, "import_s": 2.0}


def _row(design: Path, sim_name: str, drag_from_simulation: bool) -> dict:
    import srtfs

    start = time.perf_counter()
    result = srtfs.import_ork(design, tempfile.mkdtemp(prefix="srtfs-ork-"), simulation=sim_name,
                              drag_from_simulation=drag_from_simulation)
    import_s = time.perf_counter() - start
    from srtfs.formats.openrocket import read_ork

    sim = read_ork(design).simulation(sim_name)
    res = srtfs.simulate(result.config, flights=1, seed=1)
    apogee = float(res.events["apogee_agl_m"][0])
    return {
        "design": design.stem, "simulation": sim_name, "drag": "openrocket" if drag_from_simulation else "buildup",
        "import_s": round(import_s, 3),
        "mass_kg": result.liftoff_mass_kg, "or_mass_kg": float(sim.series["Mass"][0]),
        "cg_m": result.liftoff_cg_m, "or_cg_m": float(sim.series["CG location"][0]),
        "apogee_m": apogee, "or_apogee_m": sim.summary["maxaltitude"],
    }


def main() -> dict:
    if not DATA.is_dir():
        return {"skipped": f"{DATA} is absent"}
    from srtfs.formats.openrocket import read_ork

    rows = []
    for design in sorted(DATA.glob("*.ork")):
        read = read_ork(design)
        if len(read.stages) > 1:
            continue
        for sim in read.simulations:
            for from_sim in (False, True):
                row = _row(design, sim.name, from_sim)
                rows.append(row)
                print(f"{row['design'][:26]:<26} {row['simulation'][:22]:<22} {row['drag']:<10} "
                      f"mass {100 * (row['mass_kg'] / row['or_mass_kg'] - 1):+5.2f}%  "
                      f"CG {100 * (row['cg_m'] / row['or_cg_m'] - 1):+5.2f}%  apogee "
                      f"{row['apogee_m']:7.1f} m vs {row['or_apogee_m']:7.1f} m "
                      f"({100 * (row['apogee_m'] / row['or_apogee_m'] - 1):+5.1f}%)", flush=True)
    def worst(key, ref):
        return max(abs(r[key] / r[ref] - 1) for r in rows)
    targets = {
        "liftoff mass within 1 %": worst("mass_kg", "or_mass_kg"),
        "liftoff CG within 1 %": worst("cg_m", "or_cg_m"),
        "apogee within 5 % (build-up)": max(abs(r["apogee_m"] / r["or_apogee_m"] - 1)
                                            for r in rows if r["drag"] == "buildup"),
        "import under 2 s": max(r["import_s"] for r in rows),
    }
    limits = dict(zip(targets, (TARGETS["mass"], TARGETS["cg"], TARGETS["apogee"], TARGETS["import_s"]), strict=False))
    out = {"results": rows, "targets": {k: {"met": v <= limits[k], "margin": f"worst {v:.4g}"}
                                        for k, v in targets.items()}}
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "openrocket.json").write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
