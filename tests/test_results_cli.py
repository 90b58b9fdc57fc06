"""The stats, cep, kml, plot and compare commands on a synthetic results store."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from srtfs.cli import main
from srtfs.core.records import (
    EVENT_NAMES,
    TRAJECTORY_VARS,
    ChunkResult,
    HistoryAccumulator,
)
from srtfs.store import StoreWriter, open_results

G_MPS2 = 9.80665
SITE = {"latitude_deg": 32.99, "longitude_deg": -106.97, "elevation_m": 1400.0}
DT_S = 0.5
STATS_KEYS = {"mean", "std", "min", "max", "p2_5", "p50", "p97_5"}
SPEC_EVENTS = ["apogee_agl_m", "apogee_time_s", "max_speed_mps", "max_mach",
               "max_acceleration_mps2", "rail_exit_speed_mps", "burnout_time_s",
               "landing_time_s", "landing_distance_m"]


def _accumulate(traj: dict[str, np.ndarray]) -> HistoryAccumulator:
    stack = np.stack([traj[v].astype(float) for v in TRAJECTORY_VARS])  # (V, k, T)
    flying = np.isfinite(stack[0])
    return HistoryAccumulator(
        count=flying.sum(axis=0).astype(np.int64),
        total=np.nansum(stack, axis=1), total_sq=np.nansum(stack**2, axis=1),
        minimum=np.where(flying.any(0), np.nanmin(np.where(flying, stack, np.inf), 1), np.inf),
        maximum=np.where(flying.any(0), np.nanmax(np.where(flying, stack, -np.inf), 1), -np.inf),
    )


def _chunk(number: int, flights: np.ndarray, rng, failed: int = 0) -> ChunkResult:
    """Ballistic synthetic flights: z = A − g/2 (t − t_apo)², landing at 2 t_apo."""
    n = flights.size
    apogee_m = rng.normal(1000.0, 30.0, n)
    t_apo_s = np.sqrt(2 * apogee_m / G_MPS2)
    land_e, land_n = rng.normal(150.0, 60.0, n), rng.normal(-40.0, 25.0, n)
    t = np.arange(int(2 * t_apo_s.max() / DT_S) + 2) * DT_S
    alive = t[None, :] <= 2 * t_apo_s[:, None]
    frac = t[None, :] / (2 * t_apo_s[:, None])
    z = apogee_m[:, None] - 0.5 * G_MPS2 * (t[None, :] - t_apo_s[:, None]) ** 2
    vz = -G_MPS2 * (t[None, :] - t_apo_s[:, None])
    values = {"east_m": land_e[:, None] * frac, "north_m": land_n[:, None] * frac,
              "altitude_agl_m": z, "speed_mps": np.abs(vz), "vertical_speed_mps": vz,
              "acceleration_mps2": np.full_like(z, G_MPS2)}
    traj = {v: np.where(alive, values.get(v, np.zeros_like(z)), np.nan).astype(np.float32)
            for v in TRAJECTORY_VARS}
    events = {name: np.full(n, np.nan) for name in EVENT_NAMES}
    events.update(apogee_agl_m=apogee_m, apogee_time_s=t_apo_s, landing_time_s=2 * t_apo_s,
                  max_speed_mps=G_MPS2 * t_apo_s, max_mach=G_MPS2 * t_apo_s / 340.0,
                  max_acceleration_mps2=np.full(n, G_MPS2), rail_exit_speed_mps=rng.normal(30, 1, n),
                  burnout_time_s=np.full(n, 1.0), landing_east_m=land_e, landing_north_m=land_n)
    status = np.zeros(n, np.int8)
    status[:failed] = 2
    for name in events:
        events[name][:failed] = np.nan
    return ChunkResult(chunk=number, flights=flights, status=status, events=events,
                       params={"rocket.dry_mass": rng.normal(22.5, 0.25, n)}, output_dt_s=DT_S,
                       kept_rows=flights, trajectories=traj, history=_accumulate(traj))


def _store(path, chunks=2, size=150, failed=(0, 5), flights=None, complete=True):
    rng = np.random.default_rng(2017)
    flights = flights or chunks * size
    writer = StoreWriter.create(path, config_yaml="name: synthetic\n", seed=2017, flights=flights,
                                keep_trajectories=flights, param_names=["rocket.dry_mass"],
                                site=SITE, output_dt_s=DT_S, chunk_size=size)
    for c in range(chunks):
        writer.write_chunk(_chunk(c, np.arange(c * size, (c + 1) * size), rng, failed[c]))
    writer.finalize(complete=complete)
    writer.close()
    return path


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return _store(tmp_path_factory.mktemp("store") / "synthetic.h5")


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_stats_json_equals_numpy(store, capsys):
    code, out, _ = _run(capsys, "stats", store, "--json")
    assert code == 0
    data = json.loads(out)  # nothing but the JSON object on stdout
    assert (data["flights"], data["succeeded"], data["failed"]) == (300, 295, 5)
    assert "not_flown" not in data
    assert list(data["events"])[: len(SPEC_EVENTS)] == SPEC_EVENTS
    res = open_results(store)
    ok = res.status == 0
    for name in ("apogee_agl_m", "landing_time_s"):
        x = res.events[name][ok]
        s = data["events"][name]
        assert STATS_KEYS <= set(s)
        np.testing.assert_allclose(
            [s["mean"], s["std"], s["min"], s["max"], s["p2_5"], s["p50"], s["p97_5"]],
            [x.mean(), x.std(ddof=1), x.min(), x.max(), *np.percentile(x, [2.5, 50, 97.5])],
            rtol=1e-12)
    d = np.hypot(res.events["landing_east_m"][ok], res.events["landing_north_m"][ok])
    np.testing.assert_allclose(data["events"]["landing_distance_m"]["mean"], d.mean(), rtol=1e-12)


def test_stats_table_and_history(store, capsys, tmp_path):
    code, out, _ = _run(capsys, "stats", store)
    assert code == 0 and "apogee" in out and "ft" in out and "never left the rail" in out
    code, out, _ = _run(capsys, "stats", store, "--history", "altitude_agl_m",
                        "--plot", tmp_path / "alt.png")
    assert code == 0 and "over time" in out and (tmp_path / "alt.png").stat().st_size > 0
    code, out, _ = _run(capsys, "stats", store, "--json", "--history", "altitude_agl_m")
    hist = json.loads(out)["history"]
    # t = 0: every flight is on the pad
    assert hist["mean"][0] == pytest.approx(0.0, abs=1e-3) and hist["count"][0] == 300
    code, _, err = _run(capsys, "stats", store, "--history", "altitude")
    assert code == 2 and "altitude_agl_m" in err and len(err.strip().splitlines()) <= 2


def test_cep_json_keys_and_levels(store, capsys, tmp_path):
    code, out, _ = _run(capsys, "cep", store, "--json")
    assert code == 0
    zone = json.loads(out)
    assert zone["flights"] == 295
    assert set(zone["mean_landing"]) == {"east_m", "north_m", "latitude_deg", "longitude_deg"}
    assert list(zone["cep_m"]) == ["25", "50", "75", "90", "95", "99"]
    assert [e["sigma"] for e in zone["ellipses"]] == [1, 2, 3]
    assert {"sigma", "probability", "semi_major_m", "semi_minor_m", "orientation_deg"} <= set(
        zone["ellipses"][0])
    res = open_results(store)
    ok = res.status == 0
    e, n = res.events["landing_east_m"][ok], res.events["landing_north_m"][ok]
    r = np.hypot(e - e.mean(), n - n.mean())
    np.testing.assert_allclose(zone["cep_m"]["50"], np.quantile(r, 0.5), rtol=1e-12)
    kml = tmp_path / "zone.kml"
    code, out, _ = _run(capsys, "cep", store, "--levels", "90, 50", "--json", "--kml", kml)
    assert code == 0 and list(json.loads(out)["cep_m"]) == ["50", "90"]
    ET.parse(kml)
    code, out, _ = _run(capsys, "cep", store)
    assert code == 0 and "CEP50" in out


@pytest.mark.parametrize("levels", ["abc", "50,,90", "0,50", "50,100", "-5", ""])
def test_cep_bad_levels_exit_2(store, capsys, levels):
    code, out, err = _run(capsys, "cep", store, "--levels", levels)
    assert code == 2 and "--levels" in err and out == ""


def test_cep_a_fraction_for_a_level_exits_2(store, capsys, tmp_path):
    for command in (("cep", store), ("kml", store, "-o", tmp_path / "zone.kml")):
        code, out, err = _run(capsys, *command, "--levels", "0.5,0.9")
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
        assert "--levels: 0.5 reads as 0.5 %" in err and "did you mean 50?" in err, err
    code, out, err = _run(capsys, "cep", store, "--levels", "1,50", "--json")
    assert code == 0 and list(json.loads(out)["cep_m"]) == ["1", "50"], err


def test_kml_and_plot(store, capsys, tmp_path):
    code, out, _ = _run(capsys, "kml", store, "-o", tmp_path / "out.kml")
    assert code == 0 and "out.kml" in out
    names = {e.text for e in ET.parse(tmp_path / "out.kml").getroot().iter(
        "{http://www.opengis.net/kml/2.2}name")}
    assert {"Launch site", "Landing points", "CEP rings", "Dispersion ellipses",
            "Mean trajectory"} <= names
    code, _, _ = _run(capsys, "plot", store, "-o", tmp_path / "figs")
    assert code == 0
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == ["acceleration_mps2.png", "altitude_agl_m.png", "apogee_histogram.png",
                    "landing_scatter.png", "speed_mps.png"]
    assert all((tmp_path / "figs" / p).read_bytes()[:4] == b"\x89PNG" for p in pngs)


def test_compare_apogee_units(store, capsys, tmp_path):
    code, out, _ = _run(capsys, "compare", store, "--apogee", "1000", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"measured", "predicted", "percentile", "within_2sigma"}
    assert set(data["predicted"]) == {"mean", "std", "p2_5", "p97_5"}
    assert data["within_2sigma"] is True and 20 < data["percentile"] < 80
    for argv in (["--apogee", "3280.84 ft"], ["--apogee", "3280.84", "ft"]):
        code, out, _ = _run(capsys, "compare", store, *argv, "--json")
        assert code == 0
        np.testing.assert_allclose(json.loads(out)["measured"], 1000.0, atol=1e-3)  # 0.3048 m/ft
    code, out, _ = _run(capsys, "compare", store, "--apogee", "1.5 km", "--plot", tmp_path / "a.png")
    assert code == 0 and "no" in out and (tmp_path / "a.png").stat().st_size > 0


@pytest.mark.parametrize("argv", [[], ["--apogee", "1000", "--flight-log", "x.csv"],
                                  ["--apogee", "3 kg"], ["--apogee", "tall"]])
def test_compare_usage_errors_exit_2(store, capsys, argv):
    code, out, err = _run(capsys, "compare", store, *argv)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    if argv[1:2] in (["3 kg"], ["tall"]):
        assert "--apogee" in err


def test_compare_flight_log(store, capsys, shared_data, tmp_path):
    log = shared_data / "flights" / "bella_lui_2020_flight_data.csv"
    code, out, _ = _run(capsys, "compare", store, "--flight-log", log, "--json",
                        "--plot", tmp_path / "overlay.png")
    assert code == 0
    data = json.loads(out)
    assert {"measured", "predicted", "percentile", "within_2sigma"} <= set(data)
    np.testing.assert_allclose(data["measured"], 458.97, atol=1.0)  # Bella Lui apogee, PHYSICS §7
    assert data["within_2sigma"] is False and data["percentile"] == 0.0  # 459 m vs 1000 ± 30 m
    assert (tmp_path / "overlay.png").stat().st_size > 0


def test_bad_store_paths_exit_2(capsys, tmp_path):
    for path in (tmp_path / "missing.h5", tmp_path / "not_a_store.h5"):
        if path.name.startswith("not"):
            path.write_text("hello")
        for command in ("stats", "cep", "kml -o x.kml", "plot -o figs", "compare --apogee 1"):
            name, *rest = command.split()
            code, out, err = _run(capsys, name, path, *rest)
            assert code == 2, (command, err)
            assert out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_store_without_success_exit_1(capsys, tmp_path):
    path = _store(tmp_path / "failed.h5", chunks=1, size=20, failed=(20,))
    for command in ("stats", "cep", "kml -o x.kml", "compare --apogee 1"):
        name, *rest = command.split()
        code, _, err = _run(capsys, name, path, *rest)
        assert code == 1 and "no successful" in err


def test_incomplete_store_counts_not_flown(capsys, tmp_path):
    path = _store(tmp_path / "part.h5", chunks=1, size=50, failed=(0,), flights=80,
                  complete=False)
    code, out, err = _run(capsys, "stats", path, "--json")
    data = json.loads(out)
    assert code == 0 and data["not_flown"] == 30 and data["succeeded"] == 50
    warning = (f"warning: {path} is incomplete: 50 of 80 flights flown, the numbers are theirs "
               f"(`srtfs run -o {path} --resume` flies the rest)")
    assert err.strip() == warning
    for command in ("cep --json", "safety --json", "kml -o part.kml"):  # every reader says so
        name, *rest = command.split()
        code, _, err = _run(capsys, name, path, *[str(path.parent / r) if r.endswith(".kml") else r
                                                  for r in rest])
        assert code == 0 and err.strip() == warning, (command, err)
    code, out, _ = _run(capsys, "sensitivity", path, "--json")
    assert code == 0 and json.loads(out)["flights"] == 50  # the flights flown, not the store's 80


def test_store_with_nothing_flown_says_so(capsys, tmp_path):
    empty = _store(tmp_path / "empty.h5", chunks=0, size=20, flights=40, complete=False)
    failed_and_unflown = _store(tmp_path / "half.h5", chunks=1, size=20, failed=(20,), flights=40,
                                complete=False)
    for command in ("stats", "cep", "kml -o x.kml", "compare --apogee 1", "safety", "plot -o figs",
                    "sensitivity"):
        name, *rest = command.split()
        code, _, err = _run(capsys, name, empty, *rest)
        assert code == 1 and err.strip() == (f"error: {empty}: no flight flown yet (0 of 40); "
                                             f"`srtfs run -o {empty} --resume` flies them"), err
        if name in ("safety", "plot", "sensitivity"):
            continue
        code, _, err = _run(capsys, name, failed_and_unflown, *rest)
        assert code == 1 and "no successful flight among 40 (20 " in err and ", 20 not flown yet)" in err, err


def test_plot_keeps_an_existing_sensitivity_png(store, capsys, tmp_path):
    figs = tmp_path / "figs"
    figs.mkdir()
    (figs / "sensitivity.png").write_bytes(b"an earlier chart")
    code, out, err = _run(capsys, "plot", store, "-o", figs, "--sensitivity")
    assert code == 2 and "sensitivity.png" in err and "--overwrite" in err and out == ""
    assert (figs / "sensitivity.png").read_bytes() == b"an earlier chart"
    assert list(figs.iterdir()) == [figs / "sensitivity.png"]  # refused before any work
    code, _, err = _run(capsys, "plot", store, "-o", figs, "--sensitivity", "--overwrite")
    assert code == 0, err
    assert (figs / "sensitivity.png").read_bytes()[:4] == b"\x89PNG"
    code, _, err = _run(capsys, "plot", store, "-o", tmp_path / "other")  # no --sensitivity:
    assert code == 0, err  # sensitivity.png is not one of its names


def test_plot_sensitivity_of_one_flight_has_no_numpy_warning(capsys, tmp_path):
    one = _store(tmp_path / "one.h5", chunks=1, size=1, failed=(0,))
    code, _, err = _run(capsys, "plot", one, "-o", tmp_path / "figs", "--sensitivity")
    assert code == 0 and "warning" not in err, err
    assert (tmp_path / "figs" / "sensitivity.png").is_file()


def _wide_store(path):
    """The synthetic store with the numbers of a two-stage store: max q of 178 kPa, a landing
    latitude and longitude, and a constant event."""
    import h5py

    _store(path, chunks=1, size=100, failed=(0,))
    rng = np.random.default_rng(5)
    with h5py.File(path, "r+") as f:
        f["events/max_dynamic_pressure_pa"][...] = rng.normal(177918.4, 180.0, 100)
        f["events/landing_latitude_deg"][...] = rng.normal(32.989382, 0.005, 100)
        f["events/landing_longitude_deg"][...] = rng.normal(-106.929879, 0.01, 100)
        f["events/separation_time_s"][...] = np.full(100, 10.350000000000001)  # mean: 10.349..98
    return path


@pytest.mark.parametrize("extra", [[], ["--ci", "95"]])
def test_stats_tables_fit_80_columns(capsys, tmp_path, extra):
    from srtfs.cli.app import out_console

    path = _wide_store(tmp_path / "wide.h5")
    width = out_console._width
    out_console._width = 80
    try:
        code, out, err = _run(capsys, "stats", path, *extra)
    finally:
        out_console._width = width
    assert code == 0, err
    assert "…" not in out and max(len(line) for line in out.splitlines()[1:]) <= 80
    data = json.loads(_run(capsys, "stats", path, "--json", *extra)[1])["events"]
    lat = data["landing_latitude_deg"]
    if extra:
        assert f"{lat['ci']['mean'][0]:.6f}" in out and f"{lat['ci']['mean'][1]:.6f}" in out
        assert "low" in out and "high" in out
    else:
        assert f"{lat['mean']:.6f}" in out and f"{lat['std']:.6f}" in out
        assert f"{data['max_dynamic_pressure_pa']['max']:.0f}" in out
        row = next(line for line in out.splitlines() if line.lstrip().startswith("separation"))
        assert row.split()[3:] == ["10.4", "0.0", "10.4", "10.4", "10.4", "10.4"]
    sep = data["separation_time_s"]
    assert sep["mean"] == sep["min"] == 10.350000000000001 and sep["std"] == 0.0


@pytest.mark.parametrize("command", [["stats"], ["compare", "--apogee", "2675"], ["cep"]])
def test_a_narrow_terminal_gets_every_number_whole(capsys, tmp_path, command):
    # at 40 columns Rich had cut numbers to "176…" and dropped the event names; the table is
    # printed at its narrowest whole width instead, the terminal wrapping its lines
    from srtfs.cli.app import out_console

    path = _wide_store(tmp_path / "wide.h5")
    width = out_console._width
    out_console._width = 40
    try:
        code, out, err = _run(capsys, command[0], path, *command[1:])
    finally:
        out_console._width = width
    assert code == 0, err
    assert "…" not in out, out
    if command[0] == "stats":
        data = json.loads(_run(capsys, "stats", path, "--json")[1])["events"]
        assert f"{data['landing_latitude_deg']['mean']:.6f}" in out, out
        assert f"{data['max_dynamic_pressure_pa']['max']:.0f}" in out and "apogee AGL" in out, out
    if command[0] == "compare":
        assert "in 2σ" in out and "pctl" in out, out


def test_levels_may_be_a_range(store, capsys):
    code, out, err = _run(capsys, "cep", store, "--levels", "10:90:20", "--json")
    assert code == 0, err
    assert list(json.loads(out)["cep_m"]) == ["10", "30", "50", "70", "90"]
    for bad in ("10:90", "10:90:0", "90:10:10", "a:b:c", "0:100:50", "1:99:0.001"):
        code, out, err = _run(capsys, "cep", store, "--levels", bad)
        assert code == 2 and "--levels" in err and out == "" and len(err.strip().splitlines()) == 1


def test_an_interval_side_too_few_flights_bound_has_a_legend(tmp_path, capsys):
    path = _store(tmp_path / "few.h5", chunks=1, size=20, failed=(0,))
    for command, words in (("stats", "—: too few flights to bound that side"),
                           ("cep", "—: too few landings to bound that side (CEP99's high end")):
        code, out, _ = _run(capsys, command, path, "--ci", "95")
        assert code == 0 and words in out, out
    big = _store(tmp_path / "many.h5", chunks=2, size=150, failed=(0, 0))
    code, out, _ = _run(capsys, "stats", big, "--ci", "95")  # 300 flights bound every side
    assert code == 0 and "too few flights to bound" not in out


def test_a_report_never_writes_over_the_files_its_store_was_flown_from(tmp_path, capsys):
    # kml -o CONFIG --overwrite had replaced the config with KML, and --kml MOTOR the motor file
    import pathlib
    import shutil

    configs = pathlib.Path(__file__).resolve().parents[1] / "configs"
    for name in ("motors", "aero"):
        shutil.copytree(configs / name, tmp_path / name)
    config = tmp_path / "example.yaml"
    shutil.copy(configs / "example.yaml", config)
    store = tmp_path / "e.h5"
    assert main(["run", str(config), "-o", str(store), "--flights", "3", "-q", "--workers", "1"]) == 0
    motor = tmp_path / "motors" / "N2500_example.eng"
    before = {p: p.read_bytes() for p in (config, motor)}
    for args in (["kml", str(store), "-o", str(config), "--overwrite"],
                 ["cep", str(store), "--kml", str(motor), "--overwrite"],
                 ["stats", str(store), "--history", "altitude_agl_m", "--plot", str(config), "--overwrite"]):
        capsys.readouterr()
        assert main(args) == 2, args
        assert "is an input of this command" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in (config, motor)} == before
    assert open_results(store).attrs["config_file"] == str(config.resolve())


def test_tables_in_ascii_line_up_and_words_stay_whole(tmp_path, monkeypatch):
    # ASCII forms ("sigma" for σ) were put in after Rich laid the columns out: rows and rules no
    # longer lined up; at 30 columns a label broke mid-word ("quarter-al / titude")
    import importlib
    import io

    from rich.console import Console
    from rich.table import Table

    from srtfs.analysis.cep import landing_zone
    from srtfs.render.tables import cep_table

    app = importlib.import_module("srtfs.cli.app")  # (the module: srtfs.cli.app the name is its Typer app)

    class AsciiConsole(Console):
        encoding = property(lambda self: "ascii")

    ascii_console = AsciiConsole(file=io.StringIO(), width=120, highlight=False, soft_wrap=True, emoji=False)
    monkeypatch.setattr(app, "out_console", ascii_console)
    app.show_table(cep_table(landing_zone(open_results(_wide_store(tmp_path / "wide.h5")))))
    text = ascii_console.file.getvalue()
    text.encode("ascii")
    ellipses = [line for line in text.splitlines() if line.startswith("|")][-5:]  # its header, rule, rows
    assert "sigma" in text and len({len(line) for line in ellipses}) == 1, ellipses
    narrow = Console(file=io.StringIO(), width=30, highlight=False, soft_wrap=True, emoji=False)
    monkeypatch.setattr(app, "out_console", narrow)
    table = Table()
    table.add_column("label")
    table.add_column("value", justify="right")
    table.add_row("quarter-altitude radius", "2506 m (8222 ft)")
    app.show_table(table)
    assert "quarter-altitude" in narrow.file.getvalue(), narrow.file.getvalue()
