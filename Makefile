# Quick start: `make bench` and `make test` each do all set-up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: install bench test lint lint-ruff lint-imports lint-types format clean

$(STAMP): pyproject.toml constraints.txt scripts/sysdeps.sh
	bash scripts/sysdeps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[test]'
	$(PY) -m lostmetric.benchmark.warmup || echo "lostmetric: compiling failed; the code compiles on first use"
	touch $(STAMP)

install: $(STAMP)

bench: $(STAMP)
	$(VENV)/bin/lostmetric bench --out out/bench

# The tests run only on code that passes the style, import-contract and type checks.
test: lint
	$(PY) -m pytest -q

# Style, the import contracts of pyproject.toml ([tool.importlinter]) and the types.
lint: lint-ruff lint-imports lint-types

lint-ruff: $(STAMP)
	$(PY) -m ruff check src tests benchmarks
	$(PY) -m ruff format --check src tests benchmarks

lint-imports: $(STAMP)
	$(VENV)/bin/lint-imports

lint-types: $(STAMP)
	$(PY) -m mypy src

format: $(STAMP)
	$(PY) -m ruff format src tests benchmarks
	$(PY) -m ruff check --fix src tests benchmarks

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache
