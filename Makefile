# srtfs: every target creates .venv itself on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench clean fuzz

# Python may write bytecode into .venv and src/ here: with PYTHONDONTWRITEBYTECODE set (as in
# many CI images) and uv's install, which compiles none, every srtfs process would compile the
# sources of numba, numpy, pydantic... anew (2 s of a 4 s one-flight run). Each module is then
# compiled once, at its first import; compiling all of site-packages at install costs 23 s.
unexport PYTHONDONTWRITEBYTECODE

# uv installs in seconds what pip takes most of a minute for; pip is the fallback
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q uv && $(BIN)/uv pip install -q --python $(BIN)/python -e ".[test,dask]" \
	  || $(BIN)/python -m pip install -q -e ".[test,dask]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/srtfs run configs/example.yaml -o example.h5 --overwrite
	$(BIN)/srtfs cep example.h5 --kml example.kml --overwrite
	$(BIN)/srtfs plot example.h5 -o example_plots --overwrite

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/lint-imports --no-cache
	$(BIN)/python tests/module_size.py

test: lint
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/uv pip install -q --python $(BIN)/python -e ".[bench]" || $(BIN)/python -m pip install -q -e ".[bench]"
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) example.h5 example.kml example_plots

fuzz: $(STAMP)
	SRTFS_FUZZ=long $(BIN)/python -m pytest -q -p no:cacheprovider tests/test_fuzz.py
