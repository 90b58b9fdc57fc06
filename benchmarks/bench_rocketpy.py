"""Speed against RocketPy 1.13, side by side in the same run, for its Calisto rocket.

* **One flight, whole processes, warm cache**: ``srtfs run benchmarks/configs/calisto.yaml
  --flights 1 --workers 1`` (import, config, the flight, the HDF5 store) against
  ``python benchmarks/rocketpy_flight.py`` (import RocketPy, build Calisto, one ``Flight``),
  median of ``--repeats`` each after one untimed run. Targets: srtfs < 1.5 s and faster
  than RocketPy's process.
  ``process_parts.py`` splits the srtfs process: imports, config, the engine's load from the
  cache, the flight, the store.
* **RocketPy's ``Flight`` alone**: the median of ``--repeats`` runs in this process (the
  rocket built once), calm and with the batch's 5 m/s west wind; and a small serial
  ``MonteCarlo`` of stochastic flights with dispersions like ``configs/example.yaml``'s.
* **2,000 flights on one worker**: Calisto with the example's dispersions and per-step noise
  and the 5 m/s wind, the default store (1,000 kept trajectories), as a whole ``srtfs run
  --workers 1`` process (median of ``--batch-repeats``) and as ``srtfs.run`` in this process.
  Target: srtfs's per-flight time ≥ 200x RocketPy's ``Flight`` (the windy one, same wind).
  Also in pairs: before each batch process RocketPy's ``Flight`` again (median of 3), each
  pair's ratio and their median (this machine's speed drifts within minutes).

Writes ``benchmarks/results/rocketpy_speed.json`` (every run, the medians, the ratios, the
targets met or missed, the load average).

    .venv/bin/python benchmarks/bench_rocketpy.py [--flights 2000] [--repeats 5] [--mc 10]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import yaml

from common import (  # benchmarks/common.py (this folder is on sys.path)
    BIN,
    CALISTO,
    EXAMPLE,
    SRTFS,
    at_least,
    below,
    config_file,
    machine,
    peak_rss_mb,
    repeat_process,
    timed_process,
    write_result,
)

HERE = Path(__file__).resolve().parent
WIND_SPEED_MPS, WIND_FROM_DEG = 5.0, 270.0  # the example's mean wind: 5 m/s from the west
TARGET_RATIO = 200.0
ONE_FLIGHT_TARGET_S = 1.5
KEEP = 1000  # the default store: 1,000 kept trajectories


def _calisto():
    """The accuracy script's module (RocketPy's Calisto builder, the srtfs config path)."""
    spec = importlib.util.spec_from_file_location("rocketpy_calisto", HERE / "bench_rocketpy_calisto.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def batch_blocks() -> dict:
    """What the 2,000-flight batch changes in Calisto's config: the example's wind speed and
    direction (constant with height), its dispersions and per-step noise."""
    example = yaml.safe_load(EXAMPLE.read_text())
    return {"wind": {"speed": f"{WIND_SPEED_MPS} m/s", "direction": f"{WIND_FROM_DEG} deg",
                     "profile": "constant"},
            "uncertainty": example["uncertainty"]}


def time_srtfs_in_process(cfg_path: Path, flights: int) -> dict:
    """``srtfs.run`` of the batch on one worker into a temporary store (the engine loaded by
    an untimed one-flight run first; imports and config not timed)."""
    import srtfs
    from srtfs.store import open_results

    cfg = srtfs.load_config(cfg_path)
    with tempfile.TemporaryDirectory(prefix="srtfs-bench-") as tmp:
        srtfs.run(cfg, Path(tmp) / "warm.h5", flights=1, workers=1)
        out = Path(tmp) / "calisto.h5"
        t0, c0 = time.perf_counter(), time.process_time()
        srtfs.run(cfg, out, flights=flights, workers=1)
        wall_s, cpu_s = time.perf_counter() - t0, time.process_time() - c0
        res = open_results(out)
        ok = int((res.events["status"] == 0).sum()) if "status" in res.events else flights
    return {"flights": flights, "succeeded": ok, "wall_s": wall_s, "cpu_s": cpu_s,
            "flights_per_s": flights / wall_s, "ms_per_flight": 1000.0 * wall_s / flights,
            "workers": 1, "keep_trajectories": int(cfg.simulation.keep_trajectories),
            "dispersions": sorted(cfg.uncertainty.dispersions), "noise": sorted(cfg.uncertainty.noise),
            "peak_rss_mb_this_process": peak_rss_mb()}


def time_rocketpy_flights(repeats: int, wind: float | None) -> dict:
    """Median wall time of ``repeats`` RocketPy ``Flight`` runs (the rocket built once, calm or
    with a wind toward the east)."""
    from rocketpy import Flight

    rc = _calisto()
    parts = rc.rocketpy_calisto(wind_east_mps=wind) if wind else rc.rocketpy_calisto()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        Flight(rocket=parts["rocket"], environment=parts["env"], **rc.RAIL)
        times.append(time.perf_counter() - t0)
    median = statistics.median(times)
    return {"runs": repeats, "wind_east_mps": wind or 0.0, "wall_s": times, "median_s": median,
            "flights_per_s": 1.0 / median}


def paired_ratios(batch_cmd: list[str], flights: int, pairs: int) -> dict:
    """The ratio measured in pairs a few seconds apart: RocketPy's ``Flight`` (median of 3 in
    this process), then the srtfs batch as a whole process; the median of the pairs' ratios.
    This machine's speed drifts by tens of percent within minutes, and each side of a ratio
    taken minutes apart may see another machine."""
    ratios, rows = [], []
    for _ in range(pairs):
        rp = time_rocketpy_flights(3, wind=WIND_SPEED_MPS)["median_s"]
        run = timed_process(batch_cmd)
        ratios.append(rp / (run["wall_s"] / flights))
        rows.append({"rocketpy_flight_s": rp, "srtfs_batch_s": run["wall_s"], "ratio": ratios[-1]})
    return {"pairs": rows, "median_ratio": statistics.median(ratios)}


def time_rocketpy_montecarlo(flights: int) -> dict:
    """A serial RocketPy ``MonteCarlo`` of ``flights`` stochastic flights."""
    from rocketpy import Flight, MonteCarlo
    from rocketpy.stochastic import (
        StochasticEnvironment,
        StochasticFlight,
        StochasticNoseCone,
        StochasticParachute,
        StochasticRocket,
        StochasticSolidMotor,
        StochasticTail,
        StochasticTrapezoidalFins,
    )

    rc = _calisto()
    p = rc.rocketpy_calisto(wind_east_mps=WIND_SPEED_MPS)
    flight = Flight(rocket=p["rocket"], environment=p["env"], **rc.RAIL)
    # The example's dispersions, as RocketPy takes them (normal, same standard deviations):
    # dry mass 0.25 kg; elevation 0.5°; wind U(2, 8) m/s -> factor sigma 1.732/5; thrust 3 %
    # (as total impulse); CD 5 %; main Cd·A ±10 % uniform -> sigma 0.577 m². RocketPy has no
    # wind-direction factor for a constant wind, nor per-step noise.
    s_env = StochasticEnvironment(p["env"], wind_velocity_x_factor=(1.0, 1.732 / WIND_SPEED_MPS))
    s_motor = StochasticSolidMotor(p["motor"], total_impulse=(p["motor"].total_impulse,
                                                              0.03 * p["motor"].total_impulse))
    s_rocket = StochasticRocket(p["rocket"], mass=0.25, power_off_drag_factor=(1.0, 0.05),
                                power_on_drag_factor=(1.0, 0.05))
    s_rocket.add_motor(s_motor)  # positions: the nominal rocket's
    # surfaces wrapped here: RocketPy 1.13 fails to wrap a plain NoseCone itself
    s_rocket.add_nose(StochasticNoseCone(p["nose"]))
    s_rocket.add_trapezoidal_fins(StochasticTrapezoidalFins(p["fins"]))
    s_rocket.add_tail(StochasticTail(p["tail"]))
    s_rocket.set_rail_buttons(p["buttons"], lower_button_position=(-0.6182, 0.0))
    s_rocket.add_parachute(StochasticParachute(p["main"], cd_s=(10.0, 0.577)))
    s_rocket.add_parachute(p["drogue"])
    s_flight = StochasticFlight(flight, inclination=(rc.RAIL["inclination"], 0.5))
    with tempfile.TemporaryDirectory(prefix="rocketpy-mc-") as tmp:
        mc = MonteCarlo(filename=str(Path(tmp) / "calisto"), environment=s_env, rocket=s_rocket,
                        flight=s_flight)
        t0 = time.perf_counter()
        mc.simulate(number_of_simulations=flights, append=False, parallel=False)
        wall_s = time.perf_counter() - t0
        done = int(mc.num_of_loaded_sims) if hasattr(mc, "num_of_loaded_sims") else flights
    return {"flights": flights, "completed": done, "wall_s": wall_s,
            "flights_per_s": flights / wall_s, "parallel": False}



def process_parts(repeats: int) -> dict:
    """Medians over ``repeats`` processes of ``process_parts.py`` (where a one-flight process's
    time goes); the bare interpreter's start-up beside them."""
    runs = [json.loads(timed_process([str(BIN / "python"), str(HERE / "process_parts.py"),
                                      str(CALISTO)])["stdout"]) for _ in range(repeats)]
    out = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    out["python_startup_s"] = statistics.median(
        timed_process([str(BIN / "python"), "-c", "pass"])["wall_s"] for _ in range(repeats))
    return out


def _srtfs_cmd(cfg: Path, flights: int, out: Path) -> list[str]:
    return [SRTFS, "run", str(cfg), "--flights", str(flights), "--workers", "1", "-q", "-o", str(out),
            "--overwrite"]


def main(flights: int = 2000, repeats: int = 5, mc_flights: int = 10, batch_repeats: int = 3) -> dict:
    """Time both, write ``results/rocketpy_speed.json``, return the result dict."""
    reason = _calisto().skip_reason()
    if reason:
        print(f"bench_rocketpy: skipped: {reason}")
        return {"skipped": reason}
    warnings.filterwarnings("ignore")
    result = {"benchmark": "rocketpy_speed", "machine": machine(), "target_ratio": TARGET_RATIO,
              "wind": {"speed_mps": WIND_SPEED_MPS, "from_deg": WIND_FROM_DEG, "profile": "constant"},
              "command": f".venv/bin/python benchmarks/bench_rocketpy.py --flights {flights} "
                         f"--repeats {repeats} --mc {mc_flights} --batch-repeats {batch_repeats}"}
    tmp = Path(tempfile.mkdtemp(prefix="srtfs-bench-"))
    rp_script = [str(BIN / "python"), str(HERE / "rocketpy_flight.py")]
    with config_file(CALISTO, {"simulation.keep_trajectories": KEEP}, batch_blocks()) as batch_cfg:
        print(f"bench_rocketpy: one flight, whole processes x{repeats} (srtfs, RocketPy) ...", flush=True)
        result["srtfs_process_1_flight"] = repeat_process(
            _srtfs_cmd(CALISTO, 1, tmp / "one.h5"), repeats, warm=1)
        result["rocketpy_process_1_flight"] = repeat_process(rp_script, repeats, warm=1)
        result["srtfs_process_1_flight_parts"] = process_parts(repeats)
        print(f"bench_rocketpy: RocketPy Flight x{repeats} (calm, and 5 m/s wind) ...", flush=True)
        result["rocketpy_flight_calm"] = time_rocketpy_flights(repeats, wind=None)
        result["rocketpy_flight"] = time_rocketpy_flights(repeats, wind=WIND_SPEED_MPS)
        if mc_flights > 0:
            print(f"bench_rocketpy: RocketPy MonteCarlo x{mc_flights} ...", flush=True)
            try:
                result["rocketpy_montecarlo"] = time_rocketpy_montecarlo(mc_flights)
            except Exception as exc:  # a RocketPy API change must not lose the other figures
                result["rocketpy_montecarlo"] = {"error": f"{type(exc).__name__}: {exc}"}
        print(f"bench_rocketpy: srtfs {flights} flights on one worker, whole process "
              f"x{batch_repeats} ...", flush=True)
        batch = repeat_process(_srtfs_cmd(batch_cfg, flights, tmp / "batch.h5"), batch_repeats)
        batch["command"] = batch["command"].replace(
            batch_cfg.name, "<calisto.yaml + example uncertainty + 5 m/s wind, keep 1000>")
        batch.update(flights=flights, flights_per_s=flights / batch["median_s"],
                     ms_per_flight=1000.0 * batch["median_s"] / flights)
        result["srtfs_process_batch"] = batch
        print(f"bench_rocketpy: the ratio in pairs (a RocketPy Flight, then the srtfs batch) "
              f"x{batch_repeats} ...", flush=True)
        result["paired"] = paired_ratios(_srtfs_cmd(batch_cfg, flights, tmp / "batch.h5"), flights,
                                         batch_repeats)
        print(f"bench_rocketpy: srtfs {flights} flights on one worker, srtfs.run in process ...",
              flush=True)
        result["srtfs_in_process_batch"] = time_srtfs_in_process(batch_cfg, flights)
    one, rp_one = result["srtfs_process_1_flight"], result["rocketpy_process_1_flight"]
    rp_flight = result["rocketpy_flight"]["median_s"]
    ratio_process = rp_flight / (batch["median_s"] / flights)
    ratio_in = rp_flight / (result["srtfs_in_process_batch"]["wall_s"] / flights)
    result["ratio_vs_rocketpy_flight"] = ratio_process
    result["ratio_vs_rocketpy_flight_in_process"] = ratio_in
    mc = result.get("rocketpy_montecarlo", {})
    if "flights_per_s" in mc:
        result["ratio_vs_rocketpy_montecarlo"] = batch["flights_per_s"] / mc["flights_per_s"]
    result["targets"] = {
        "one_flight_process_under_1.5s": below(
            "one Calisto flight, whole srtfs run process, warm cache < 1.5 s", one["median_s"],
            ONE_FLIGHT_TARGET_S),
        "one_flight_faster_than_rocketpy_process": below(
            "one flight: srtfs process faster than RocketPy's process", one["median_s"],
            rp_one["median_s"]),
        f"{flights}_flights_200x_rocketpy_flight": at_least(
            f"{flights} flights on one worker (whole process) >= 200x RocketPy's per-flight time",
            ratio_process, TARGET_RATIO),
        f"{flights}_flights_200x_rocketpy_flight_paired": at_least(
            f"{flights} flights on one worker (whole process, each beside a RocketPy Flight) >= 200x",
            result["paired"]["median_ratio"], TARGET_RATIO),
        f"{flights}_flights_200x_rocketpy_flight_in_process": at_least(
            f"{flights} flights on one worker (srtfs.run in process) >= 200x RocketPy's Flight",
            ratio_in, TARGET_RATIO),
    }
    result["results"] = [
        {"case": "srtfs run, 1 flight (process)", "flights": 1, "median_s": one["median_s"],
         "flights_per_s": 1 / one["median_s"], "peak_rss_mb": one["peak_rss_mb"]},
        {"case": "RocketPy, 1 flight (process)", "flights": 1, "median_s": rp_one["median_s"],
         "flights_per_s": 1 / rp_one["median_s"], "peak_rss_mb": rp_one["peak_rss_mb"]},
        {"case": f"srtfs run, {flights} flights (process)", "flights": flights, "workers": 1,
         "median_s": batch["median_s"], "flights_per_s": batch["flights_per_s"],
         "peak_rss_mb": batch["peak_rss_mb"]},
    ]
    print(f"srtfs 1 flight {one['median_s']:.2f} s vs RocketPy process {rp_one['median_s']:.2f} s | "
          f"RocketPy Flight {rp_flight:.3f} s | srtfs {flights} flights {batch['median_s']:.2f} s "
          f"= {batch['ms_per_flight']:.2f} ms/flight | ratio {ratio_process:.0f}x "
          f"(in pairs {result['paired']['median_ratio']:.0f}x, in process {ratio_in:.0f}x; "
          f"target {TARGET_RATIO:g}x)")
    return write_result("rocketpy_speed", result)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=2000, help="srtfs batch size")
    parser.add_argument("--repeats", type=int, default=5, help="one-flight processes and Flight runs")
    parser.add_argument("--mc", type=int, default=10, help="RocketPy MonteCarlo flights (0: skip)")
    parser.add_argument("--batch-repeats", type=int, default=3, help="srtfs batch processes")
    args = parser.parse_args()
    main(args.flights, args.repeats, args.mc, args.batch_repeats)
