# flexarm: the two commands are `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench bench-peers clean venv vendor-three

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e ".[test,bench]"
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/flexarm reproduce --out out

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist loadfile

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples

bench: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m benchmarks

# flexarm beside MuJoCo and Exudyn (installs the optional `peers` extra into the venv first)
$(VENV)/.peers: $(STAMP) pyproject.toml
	$(BIN)/pip install -q -e ".[test,bench,peers]"
	touch $(VENV)/.peers

bench-peers: $(VENV)/.peers
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_peers

# Rebuild the committed three.js bundle of the 3D view from npm (needs Node.js; see the script).
vendor-three:
	tools/vendor_three.sh

clean:
	rm -rf $(VENV) out build *.egg-info src/*.egg-info
