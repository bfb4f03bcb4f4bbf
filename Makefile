# The two commands a newcomer needs:  `make demo`  and  `make test`.
# Each builds what it needs by itself: system GL libraries (when root and missing),
# a virtual environment in .venv, and the package with its dev extras.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench reproduce system-deps clean

demo: $(STAMP)
	$(BIN)/adcs-mj demo

# on every core (pytest-xdist); a module's tests stay on one worker, so its module-scoped
# fixtures (simulated runs, rendered reports) are built once
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadscope

lint: $(STAMP)
	$(BIN)/ruff check adcs_mj controllers tests bench

bench: $(STAMP)
	$(BIN)/adcs-mj bench

reproduce: $(STAMP)
	$(BIN)/adcs-mj reproduce --out renders/report

system-deps:
	@bash scripts/install-system-deps.sh

$(STAMP): pyproject.toml scripts/install-system-deps.sh
	@bash scripts/install-system-deps.sh
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch $(STAMP)

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
