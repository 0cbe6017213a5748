# sb3-magac: two commands for a fresh machine, `make demo` and `make test`.
# Both run `install` first; a second run reuses .venv.

PYTHON ?= python3
VENV ?= .venv
# Installed first when no torch is importable in $(VENV); override for a GPU build,
# e.g. `make install TORCH_SPEC="torch==2.13.0 --index-url ..."`.
TORCH_SPEC ?= torch==2.13.0
EXTRAS ?= test,plot,tune
# pytest-xdist processes for `make test` ("auto": one per CPU; 0 runs the suite in this process)
TEST_WORKERS ?= auto
PY := $(VENV)/bin/python
STAMP := $(VENV)/.sb3-magac-installed

.PHONY: install demo test lint clean

install: $(STAMP)

$(STAMP): setup.cfg pyproject.toml
	@# (re)create the venv when it is absent or broken (e.g. an interrupted first run)
	@$(PY) -c "import sys" 2>/dev/null || { rm -rf $(VENV); $(PYTHON) -m venv $(VENV); }
	@$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install -q $(TORCH_SPEC)
	$(PY) -m pip install -q -e ".[$(EXTRAS)]"
	@touch $(STAMP)

demo: install
	$(PY) -m sb3_magac demo

test: install
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist worksteal tests

lint: install
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info demo-run
