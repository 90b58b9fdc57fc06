"""Shared by the multi-stage tests: two-body stores built from hand-made ChunkResults."""

from __future__ import annotations

import numpy as np

from srtfs.core.records import (
    EVENT_NAMES,
    TRAJECTORY_VARS,
    BodyResult,
    ChunkResult,
    HistoryAccumulator,
)
from srtfs.store import StoreWriter

DT_S = 0.1
SITE = {"latitude_deg": 32.99, "longitude_deg": -106.97, "elevation_m": 1400.0}
YAML = """name: stack
stages:
  - name: booster
    recovery: [{name: booster_chute}]
  - name: sustainer
    recovery: [{name: drogue}, {name: main}]
"""  # only what the analysis reads of it: the bodies' recovery device names
MAIN_FAILED = "recovery.main.failed"
BOOSTER_CHUTE_FAILED = "recovery.booster_chute.failed"


class StackBatch:
    """N flights of a sustainer (top) and a booster: events, params with failure flags,
    and histories of different lengths for the two bodies."""

    def __init__(self, seed: int, flights: int, keep: int, samples=(40, 25)):
        rng = np.random.default_rng(seed)
        self.flights, self.keep = flights, keep
        self.samples = samples
        self.status = {"sustainer": rng.choice(np.array([0, 0, 0, 0, 3], np.int8), flights),
                       "booster": rng.choice(np.array([0, 0, 0, 1], np.int8), flights)}
        self.events = {}
        for body, apogee_m in (("sustainer", 3000.0), ("booster", 600.0)):
            ev = {n: rng.normal(0.0, 1e3, flights) for n in EVENT_NAMES}
            ev["apogee_agl_m"] = rng.normal(apogee_m, 0.1 * apogee_m, flights)
            ev["landing_east_m"] = rng.normal(300.0, 150.0, flights)
            ev["landing_north_m"] = rng.normal(-100.0, 80.0, flights)
            ev["main_time_s"][rng.random(flights) < 0.2] = np.nan
            self.events[body] = ev
        self.params = {
            "rocket.dry_mass": rng.normal(5.0, 0.1, flights),
            MAIN_FAILED: (rng.random(flights) < 0.1).astype(float),
            BOOSTER_CHUTE_FAILED: (rng.random(flights) < 0.2).astype(float),
        }
        self.data = {body: rng.normal(50.0, 5.0, (len(TRAJECTORY_VARS), flights, t)).astype(
            np.float32) for body, t in zip(("sustainer", "booster"), samples, strict=True)}

    def chunk(self, number: int, flights) -> ChunkResult:
        flights = np.asarray(flights, np.int64)
        kept = flights[flights < self.keep]
        top = self.data["sustainer"]
        booster = BodyResult(
            name="booster", status=self.status["booster"][flights],
            events={n: v[flights] for n, v in self.events["booster"].items()},
            trajectories={v: self.data["booster"][i][kept] for i, v in enumerate(TRAJECTORY_VARS)},
        )
        return ChunkResult(
            chunk=number, flights=flights, status=self.status["sustainer"][flights],
            events={n: v[flights] for n, v in self.events["sustainer"].items()},
            params={n: v[flights] for n, v in self.params.items()},
            output_dt_s=DT_S, kept_rows=kept,
            trajectories={v: top[i][kept] for i, v in enumerate(TRAJECTORY_VARS)},
            history=HistoryAccumulator.empty(self.samples[0]),
            bodies={"booster": booster},
        )

    def chunks(self, size: int) -> list[ChunkResult]:
        return [self.chunk(c, np.arange(i, min(i + size, self.flights)))
                for c, i in enumerate(range(0, self.flights, size))]


def create(path, batch: StackBatch, chunk_size: int = 10) -> StoreWriter:
    return StoreWriter.create(
        path, config_yaml=YAML, seed=1, flights=batch.flights, keep_trajectories=batch.keep,
        param_names=sorted(batch.params), site=SITE, output_dt_s=DT_S, chunk_size=chunk_size,
        param_units={"rocket.dry_mass": "kg", MAIN_FAILED: "", BOOSTER_CHUTE_FAILED: ""},
        bodies=["sustainer", "booster"],
    )


def write_store(path, batch: StackBatch, chunk_size: int = 10) -> None:
    with create(path, batch, chunk_size) as writer:
        for chunk in batch.chunks(chunk_size):
            writer.write_chunk(chunk)
        writer.finalize(True)


def certain_two_stage(folder):
    """configs/two_stage.yaml without its dispersions and drawn failures (every flight lands the
    same way), written into ``folder`` as two.yaml with absolute motor paths: its path."""
    import pathlib

    import yaml

    config = pathlib.Path(__file__).resolve().parents[1] / "configs" / "two_stage.yaml"
    data = yaml.safe_load(config.read_text())
    data.pop("uncertainty")
    for stage in data["stages"]:
        stage["motor"]["thrust_curve"] = str(config.parent / stage["motor"]["thrust_curve"])
        for device in stage.get("recovery", []):
            device.pop("failure_probability", None)
        stage.get("ignition", {}).pop("failure_probability", None)
    path = pathlib.Path(folder) / "two.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def certain_three_stage(folder):
    """certain_two_stage with a middle stage (a copy of the sustainer on the booster's tables)
    between them: the booster burns 3.9 s and separates 1 s later, the middle lights 1 s after
    that (5.9 s), burns 3.45 s and separates 1 s after its burnout (10.35 s). Its path."""
    import copy

    import yaml

    path = certain_two_stage(folder)
    data = yaml.safe_load(path.read_text())
    booster, sustainer = data["stages"]
    middle = {**copy.deepcopy(sustainer), "name": "middle",
              "separation": {"trigger": "burnout", "delay": "1 s"}, "ignition": {"delay": "1 s"},
              "recovery": [{"name": "middle_chute", "cd_area": "1 m^2", "deploy": "apogee"}]}
    middle["rocket"].pop("geometry")
    middle["rocket"]["aerodynamics"] = copy.deepcopy(booster["rocket"]["aerodynamics"])
    sustainer["ignition"] = {"delay": "2 s"}
    data["stages"] = [booster, middle, sustainer]
    path = path.with_name("three.yaml")
    path.write_text(yaml.safe_dump(data))
    return path
