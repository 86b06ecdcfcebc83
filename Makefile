# resvib: `make test` and `make run` work on a fresh clone with only Python 3.11+.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: all derive check-generated test run bench lint docs clean check-oldest check-package \
	check-platforms

all: test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

## derive/ needs SymPy alone: its own small venv with the `derive` extra's pins (read from
## pyproject.toml), so that derive and check-generated do not wait for the whole install
## (measured on a fresh clone: about 11 s to install, 17 s to derive)
DERIVE_VENV  := .venv-derive
DERIVE_STAMP := $(DERIVE_VENV)/.installed-stamp

$(DERIVE_STAMP): pyproject.toml
	$(PYTHON) -m venv $(DERIVE_VENV)
	$(DERIVE_VENV)/bin/python -m pip install --quiet $$($(PYTHON) -c "import tomllib; \
		print(' '.join(tomllib.load(open('pyproject.toml', 'rb'))['project'] \
		['optional-dependencies']['derive']))")
	touch $(DERIVE_STAMP)

## regenerate generated/ from derive/ (deterministic)
derive: $(DERIVE_STAMP)
	$(DERIVE_VENV)/bin/python -m derive generated

## fail with a diff when the checked-in generated/ is stale
check-generated: $(DERIVE_STAMP)
	@tmp=$$(mktemp -d); \
	$(DERIVE_VENV)/bin/python -m derive $$tmp || { rm -rf $$tmp; exit 1; }; \
	if diff -ru -x __pycache__ generated $$tmp; then \
		echo "check-generated: generated/ is up to date"; rm -rf $$tmp; \
	else \
		echo "check-generated: generated/ is stale; run 'make derive'"; rm -rf $$tmp; exit 1; \
	fi

lint: $(STAMP)
	$(BIN)/ruff check .

## the suite on both cores (pytest-xdist: the same tests and results). --dist loadgroup with
## the groups of tests/conftest.py: a group per test file (as --dist loadfile), and one group
## for every file that uses the per-process reproductions (tests/golden.py), so that each
## reproduction is computed once, not once per worker (--dist loadfile computed them twice,
## ~120-150 s of CPU). Measured on the shared 2-core machine: 347 s of CPU (user + sys),
## 3 min 58 s wall, against 342 s and 8 min 53 s in one process (before: 571 s with
## --dist loadfile, 451 s in one process)
test: $(STAMP) check-generated lint
	$(BIN)/python -m pytest -n 2 --dist loadgroup

## the golden, reproduction and README tests under three other OpenBLAS kernels and NumPy's SIMD
## dispatch lowered to its baseline (other round-off; tests/platforms.py), two at a time
check-platforms: $(STAMP)
	$(BIN)/python -m tests.platforms

## reproduce every implemented thesis result into report/, on both cores (the numbers are
## the serial run's; measured once: 97 s, where the serial run took about 2 min 15 s in .ci/run)
run: $(STAMP)
	$(BIN)/resvib reproduce all --workers 2 --out report

## every figure against a fair baseline; writes benchmarks/results.json (bench extra optional)
bench: $(STAMP)
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.run

## the HTML API reference and user guide in docs/_build/html (warnings are errors)
docs: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	rm -rf docs/api docs/_build
	$(BIN)/python -m sphinx -W --keep-going -b html -q docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

## the oldest allowed set: every runtime floor of pyproject.toml exactly
## (.ci/oldest-constraints.txt) in a temporary venv, then a subset of the tests with the
## golden copy; not part of `make test` or CI (it downloads the old releases; CasADi 3.6's
## IPOPT plugin needs the system's libgfortran5)
OLDEST_TESTS ?= tests/test_model.py tests/test_chain.py tests/test_motion.py \
	tests/test_simulate.py tests/test_control.py tests/test_shaping.py tests/test_cli.py \
	tests/test_packaging.py tests/test_golden.py tests/test_reproductions.py
check-oldest:
	@tmp=$$(mktemp -d); trap 'rm -rf "$$tmp"' EXIT; \
	$(PYTHON) -m venv "$$tmp/venv" && \
	"$$tmp/venv/bin/python" -m pip install --quiet --upgrade pip && \
	"$$tmp/venv/bin/python" -m pip install --quiet --constraint .ci/oldest-constraints.txt \
		-e . pytest hypothesis sympy==1.14.0 ruckig && \
	echo "check-oldest: installed" $$("$$tmp/venv/bin/python" -m pip freeze | \
		grep -iE '^(numpy|scipy|control|casadi|matplotlib|threadpoolctl|tqdm|ruckig|pyuff|orjson)==' | tr '\n' ' ') && \
	"$$tmp/venv/bin/python" -m pytest -p no:cacheprovider $(OLDEST_TESTS) && \
	echo "check-oldest: passed with the oldest allowed dependencies"

## build the wheel and the sdist; check that both carry the built-in models and the sdist
## what its tests need (tests/test_packaging.py's slow part)
check-package: $(STAMP)
	RESVIB_PACKAGE_BUILD=1 $(BIN)/python -m pytest -p no:cacheprovider tests/test_packaging.py

clean:
	rm -rf $(VENV) $(DERIVE_VENV) report .pytest_cache
