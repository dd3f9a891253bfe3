# Teleimpedance & Haptics Console -- developer entry points.
#   make run    set up .venv and start engine + REST + console (http://127.0.0.1:8080)
#   make test   set up .venv with test extras, ensure chromium, run pytest
#   make bench  run the benchmarks
#   make check  ruff lint + format check + mypy
#   make clean  remove the venv and caches

PYTHON ?= python3
VENV ?= .venv
PIP ?= $(VENV)/bin/pip
PIP_FLAGS ?= --disable-pip-version-check -q
CHROMIUM ?= /usr/bin/chromium
ARGS ?=
PYTEST_ARGS ?=

.PHONY: all run test bench check clean venv chromium

all: test

# The venv is created only if missing.
$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

venv: $(VENV)/bin/python

# Stamp files: reinstall only when pyproject.toml changes.
$(VENV)/.installed-run: pyproject.toml $(VENV)/bin/python
	$(PIP) install $(PIP_FLAGS) -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml $(VENV)/bin/python
	$(PIP) install $(PIP_FLAGS) -e '.[test]'
	touch $@ $(VENV)/.installed-run

# Debian's chromium for the browser tests (never `playwright install`: it cannot download here).
chromium:
	@if [ ! -x $(CHROMIUM) ]; then \
		if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
		echo "chromium missing: installing Debian's chromium (may take a few minutes)"; \
		$$SUDO apt-get update -q && \
		$$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; \
	fi

run: $(VENV)/.installed-run
	$(VENV)/bin/teleimpedance serve $(ARGS)

# pytest's exit code is also written to $(VENV)/.pytest-exit (read by .ci/run).
test: $(VENV)/.installed-test chromium
	@rm -f $(VENV)/.pytest-exit; \
	rc=0; $(VENV)/bin/python -m pytest $(PYTEST_ARGS) || rc=$$?; \
	echo $$rc > $(VENV)/.pytest-exit; exit $$rc

bench: $(VENV)/.installed-run
	$(VENV)/bin/teleimpedance bench $(ARGS)

check: $(VENV)/.installed-test
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache .mypy_cache .benchmarks
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
