"""The fuzzing campaign (issue #14): hostile configs, files and damaged stores through the CLI.

Property, for every case: exit 0 with a sane result, or exit 2 with one line naming the culprit
(1 only for a run whose flights all failed, or a store with no successful flight); never a
traceback, never an internal error. `make test` runs a few dozen cases; `make fuzz`
(SRTFS_FUZZ=long) runs 10,000.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
import time

import h5py
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import srtfs
from clikit import SMALL, TINY, assert_contract, cli, tiny_data, tiny_store, write_config
from fuzzkit import BINARY, EXAMPLES, mutated_config, mutated_text
from mckit import datasets

SETTINGS = {"deadline": None, "derandomize": not EXAMPLES["config"] > 1000, "database": None,
            "suppress_health_check": list(HealthCheck)}
BASE = tiny_data()

ENG = """; a small test motor
T150 38 300 0 0.25 0.5 Testworks
0.05 150
1.0 150
1.1 0
"""
RSE = """<engine-database><engine-list>
<engine code="T150" mfg="Testworks" dia="38" len="300" initWt="500" propWt="250" delays="0">
<data>
<eng-data t="0.0" f="0.0" m="250"/>
<eng-data t="0.05" f="150" m="240"/>
<eng-data t="1.0" f="150" m="20"/>
<eng-data t="1.1" f="0" m="0"/>
</data></engine></engine-list></engine-database>
"""
THRUST_CSV = "time_s,thrust_n\n0,0\n0.05,150\n1.0,150\n1.1,0\n"
CD_CSV = "mach,cd\n0,0.5\n0.5,0.52\n1.0,0.7\n2.0,0.6\n"
RASAERO = (
    "Mach,Alpha,CD Power-Off,CD Power-On,CN,CNalpha (0 to 4 deg) (per rad),CP,Reynolds Number\n"
    "0.01,0,0.5,0.45,0,9,37,1e5\n0.01,4,0.55,0.5,0.6,9,37,1e5\n"
    "2.0,0,0.6,0.55,0,9,38,1e7\n2.0,4,0.65,0.6,0.6,9,38,1e7\n"
)
SOUNDING = ("height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n"
            "1500,85000,288,3,270\n3000,70000,278,8,280\n10000,26000,223,20,290\n")
LOG = "time (s),altitude (ft)\n0,0\n1,100\n2,350\n5,640\n8,520\n12,0\n"
FILES = {  # kind: (file name, base text, how the config names it)
    "eng": ("m.eng", ENG, "motor"),
    "rse": ("m.rse", RSE, "motor"),
    "thrust_csv": ("m.csv", THRUST_CSV, "motor"),
    "cd_csv": ("cd.csv", CD_CSV, "cd"),
    "rasaero": ("aero.csv", RASAERO, "rasaero"),
    "sounding": ("s.csv", SOUNDING, "sounding"),
    "log": ("log.csv", LOG, "log"),
}


def _config_naming(kind: str, name: str) -> dict:
    data = tiny_data()
    aero = data["rocket"]["aerodynamics"]
    if kind == "motor":
        data["motor"]["thrust_curve"] = name
    elif kind == "cd":
        aero.pop("cd")
        aero["cd_power_off"] = name
    elif kind == "rasaero":
        data["rocket"]["aerodynamics"] = {"rasaero": name}
    elif kind == "sounding":
        data["atmosphere"] = {"model": "sounding", "sounding": name}
    return data


def _flyable(folder: pathlib.Path, config: pathlib.Path) -> bool:
    """Only quick, sane configs are flown (a hostile dt or max_time would only be slow)."""
    try:
        cfg = srtfs.load_config(config)
    except srtfs.errors.SrtfsError:
        return False
    sim = cfg.simulation
    return sim.dt >= 0.01 and sim.descent_dt >= 0.05 and sim.max_time <= 400 and sim.output_dt >= 0.1


@settings(max_examples=EXAMPLES["config"], **SETTINGS)
@given(data=mutated_config(BASE), fly=st.integers(0, 24))
def test_fuzz_config(data, fly):
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        try:
            config = write_config(folder, data)
        except (yaml.YAMLError, UnicodeError, TypeError, ValueError):
            return  # not representable as YAML: nothing a user could write
        rc, out, err = cli("check", config)
        assert_contract(rc, err)
        if rc == 0:
            assert "liftoff" in out or "mass" in out
        if rc == 0 and fly == 0 and _flyable(folder, config):
            rc, _, err = cli("run", config, "-o", folder / "o.h5", "--flights", 2, "--workers", 1,
                             "--quiet")
            assert_contract(rc, err, failed_run_ok=True)
            if rc == 0:
                assert srtfs.open_results(folder / "o.h5").flights == 2


@settings(max_examples=EXAMPLES["yaml"], **SETTINGS)
@given(text=mutated_text(TINY.read_text()))
def test_fuzz_yaml_text(text):
    with tempfile.TemporaryDirectory() as tmp:
        config = pathlib.Path(tmp) / "c.yaml"
        config.write_text(text, encoding="utf-8")
        rc, _, err = cli("check", config)
        assert_contract(rc, err)


@pytest.fixture(scope="module")
def log_store(tmp_path_factory) -> pathlib.Path:
    return tiny_store(tmp_path_factory.mktemp("fuzz"))


@settings(max_examples=EXAMPLES["files"], **SETTINGS)
@given(kind=st.sampled_from(sorted(FILES)), body=st.data())
def test_fuzz_input_files(log_store, kind, body):
    name, base, role = FILES[kind]
    raw = body.draw(st.one_of(mutated_text(base).map(lambda t: t.encode("utf-8")),
                              BINARY, st.just(b"")))
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        (folder / name).write_bytes(raw)
        if role == "log":
            rc, out, err = cli("compare", log_store, "--flight-log", folder / name, "--json")
            assert_contract(rc, err)
            if rc == 0:
                assert "measured" in json.loads(out)
            return
        rc, _, err = cli("check", write_config(folder, _config_naming(role, name)))
        assert_contract(rc, err)
        if rc == 2:
            assert name in err or "rocket.aerodynamics" in err or "motor" in err, err


# --- damaged stores -----------------------------------------------------------------------------

FLIGHTS, CHUNK = 20, 5


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzzstore")
    data = yaml.safe_load(SMALL.read_text())
    data["simulation"].update(flights=FLIGHTS, chunk_size=CHUNK)
    config = folder / "small.yaml"
    config.write_text(yaml.safe_dump(data))
    ref = srtfs.run(srtfs.load_config(config), folder / "ref.h5", workers=1)
    with h5py.File(ref, "r") as f:
        names = []
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        attrs = list(f.attrs)
    return ref, ref.read_bytes(), sorted(names), attrs, datasets(ref)


def _damage(draw, ref_bytes: bytes, names, attrs, path: pathlib.Path) -> str:
    # Bytes flipped anywhere in the file ("flip", "zero") made HDF5 2.0 itself loop forever
    # decoding a damaged global heap (inside H5HG__cache_heap_deserialize); srtfs.store.heaps now
    # names that damage first, but a damaged B-tree node (a sibling address zeroed) can still
    # crash libhdf5, which would end this in-process campaign: SRTFS_FUZZ_ANYWHERE=1 only.
    kinds = ["truncate", "chunk", "chunk", "chunk", "remove", "attribute"]
    if os.environ.get("SRTFS_FUZZ_ANYWHERE"):
        kinds += ["flip", "flip", "zero"]
    kind = draw(st.sampled_from(kinds))
    data = bytearray(ref_bytes)
    if kind == "truncate":
        data = data[:draw(st.integers(0, len(data) - 1))]
    elif kind == "flip":
        for _ in range(draw(st.integers(1, 8))):
            data[draw(st.integers(0, len(data) - 1))] ^= draw(st.integers(1, 255))
    elif kind == "zero":
        start = draw(st.integers(0, len(data) - 1))
        data[start:start + draw(st.integers(1, 4096))] = b"\x00" * len(data[start:start + 4096])
    path.write_bytes(bytes(data[:len(ref_bytes)] if kind != "truncate" else data))
    if kind == "chunk":
        with h5py.File(path, "r") as f:
            chunked = [n for n in names if f[n].chunks and f[n].id.get_num_chunks()]
            name = draw(st.sampled_from(chunked))
            info = f[name].id.get_chunk_info(draw(st.integers(0, f[name].id.get_num_chunks() - 1)))
        with open(path, "r+b") as fh:
            fh.seek(info.byte_offset + draw(st.integers(0, info.size - 1)))
            byte = fh.read(1)
            fh.seek(-1, 1)
            fh.write(bytes([byte[0] ^ draw(st.integers(1, 255))]))
    elif kind == "remove":
        with h5py.File(path, "r+") as f:
            del f[draw(st.sampled_from(names))]
    elif kind == "attribute":
        with h5py.File(path, "r+") as f:
            del f.attrs[draw(st.sampled_from(attrs))]
    return kind


@settings(max_examples=EXAMPLES["store"], **SETTINGS)
@given(body=st.data(), command=st.sampled_from(["stats", "stats_json", "cep", "kml", "compare",
                                                "resume"]))
def test_fuzz_damaged_store(reference, body, command):
    ref, ref_bytes, names, attrs, ref_datasets = reference
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        path = folder / "d.h5"
        kind = _damage(body.draw, ref_bytes, names, attrs, path)
        args = {
            "stats": ["stats", path], "stats_json": ["stats", path, "--json"],
            "cep": ["cep", path, "--json"], "kml": ["kml", path, "-o", folder / "o.kml"],
            "compare": ["compare", path, "--apogee", "130"],
            "resume": ["run", "-o", path, "--resume", "--quiet", "--workers", 1],
        }[command]
        started = time.perf_counter()
        rc, out, err = cli(*args)
        if os.environ.get("SRTFS_FUZZ_TRACE"):
            print(f"{time.perf_counter() - started:.2f}s {kind} {command} rc={rc}", flush=True)
        assert_contract(rc, err, failed_run_ok=True)
        if rc == 0 and command == "stats_json":
            assert json.loads(out)["flights"] == FLIGHTS
        if rc == 0 and command == "resume" and kind == "chunk":
            got = datasets(path)  # a repaired store is the uninterrupted one
            assert got.keys() == ref_datasets.keys()
            assert [k for k in got if got[k] != ref_datasets[k]] == []
