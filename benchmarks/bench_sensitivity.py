"""Sensitivity and convergence figures quoted in docs/sensitivity.md.

* Ishigami (PHYSICS.md §6): SALib's estimators through srtfs's design and store order,
  N = 512 and 4096, against the analytic indices.
* ``srtfs sensitivity`` wall time on a 10,000-flight store (random design, and a Sobol
  design of about 10,000 flights), target < 5 s.
* ``--until``: flights needed vs flown.

    .venv/bin/python benchmarks/bench_sensitivity.py [CONFIG]   (default configs/example.yaml)
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
ISHIGAMI = {"S1": (0.3139, 0.4424, 0.0), "ST": (0.5576, 0.4424, 0.2437)}


def _ishigami(n: int, seed: int = 3) -> dict:
    from srtfs.analysis.sensitivity import sobol_indices
    from srtfs.montecarlo.design import store_order, unit_design

    rows = unit_design(3, n, seed)
    x = -np.pi + 2.0 * np.pi * rows
    y = np.sin(x[:, 0]) + 7.0 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    got = sobol_indices(["x1", "x2", "x3"], store_order(y, n, 3), seed=seed)
    return {k: {"S1": v[0], "S1_conf": v[1], "ST": v[2], "ST_conf": v[3]} for k, v in got.items()}


def _config(path: Path, design: str):
    from srtfs.config import load_config_text

    data = yaml.safe_load(path.read_text())
    data.setdefault("uncertainty", {})["design"] = design
    return load_config_text(yaml.safe_dump(data), base_dir=path.parent, source_name=str(path))


def _timed_sensitivity(store: Path) -> float:
    from srtfs.analysis.sensitivity import sensitivity
    from srtfs.store import open_results

    t0 = time.perf_counter()
    sensitivity(open_results(store))
    return time.perf_counter() - t0


def main(config: str | None = None) -> dict:
    from srtfs.analysis.convergence import Until
    from srtfs.runner import run

    path = Path(config) if config else ROOT / "configs" / "example.yaml"
    folder = Path(tempfile.mkdtemp(prefix="srtfs-bench-sens-"))
    out: dict = {"config": str(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path),
                 "ishigami_reference": ISHIGAMI,
                 "ishigami": {str(n): _ishigami(n) for n in (512, 4096)}}
    t0 = time.perf_counter()
    random_store = run(_config(path, "random"), folder / "random.h5", flights=10_000, workers=2)
    fly_s = time.perf_counter() - t0
    out["random_10000"] = {"fly_s": fly_s, "sensitivity_s": _timed_sensitivity(random_store)}
    sobol_store = run(_config(path, "sobol"), folder / "sobol.h5", flights=10_000, workers=2)
    out["sobol_10000"] = {"sensitivity_s": _timed_sensitivity(sobol_store)}
    from srtfs.analysis.sensitivity import sensitivity
    from srtfs.store import open_results

    out["sobol_10000"]["result"] = sensitivity(open_results(sobol_store), ["apogee_agl_m", "landing_distance_m"])
    until = Until(["apogee_agl_m.mean:0.2%", "cep90:3%"])
    conv = open_results(run(_config(path, "random"), folder / "until.h5", flights=20_000, workers=1,
                            until=until)).convergence
    out["until"] = {"criteria": until.specs, "flights": conv["flights"], "reason": conv["reason"],
                    "rounds": conv["rounds"]}
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "sensitivity.json").write_text(json.dumps(out, indent=1, default=float))
    return out


if __name__ == "__main__":
    result = main(sys.argv[1] if len(sys.argv) > 1 else None)
    print(json.dumps({k: v for k, v in result.items() if k != "sobol_10000"}, indent=1, default=float)[:3000])
    print("random 10k sensitivity:", result["random_10000"], "sobol:", result["sobol_10000"]["sensitivity_s"])
