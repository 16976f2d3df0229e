# Two commands for users: `make test` and `make reproduce`. Everything else is plumbing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
CORE_SRC := $(wildcard csrc/*.c csrc/*.h) pyhybrid/_build.py
STAMP  := $(VENV)/.installed

.PHONY: test reproduce core lint bench clean check-system

test: core
	$(PY) -m pytest -q

reproduce: core
	$(VENV)/bin/snakemake --cores 2
	$(VENV)/bin/snakemake --report results/report.html

# Fail early, with the Debian package names, if the system libraries are missing.
check-system:
	@command -v pkg-config >/dev/null || { echo "pkg-config not found: apt-get install pkg-config"; exit 1; }
	@pkg-config --exists gsl || { echo "GSL not found by pkg-config: apt-get install libgsl-dev"; exit 1; }
	@command -v cc >/dev/null || { echo "no C compiler: apt-get install build-essential"; exit 1; }

$(STAMP): pyproject.toml setup.py | check-system
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

# Rebuild the compiled core in place whenever a C source or the cffi build script changes.
pyhybrid/.core-stamp: $(CORE_SRC) $(STAMP)
	$(PY) pyhybrid/_build.py
	touch $@

core: pyhybrid/.core-stamp

lint: $(STAMP)
	$(VENV)/bin/ruff check pyhybrid tests bench analysis

bench: core
	$(PY) bench/collision_cost.py --json bench/collision_cost.json

clean:
	rm -rf build pyhybrid/_hybcore* pyhybrid/.core-stamp *.egg-info
