# Quick start: `make demo` runs the demo study, `make test` runs the tests.
# Each sets up .venv on first use (python -m pip install -e ".[test]").

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test doctor clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/snakemake --cores 2

test: $(STAMP)
	$(BIN)/python -m pytest

doctor: $(STAMP)
	$(BIN)/gsm doctor

clean:
	rm -rf results logs benchmarks .snakemake
