# Quick start: `make demo` runs the demo study, `make test` runs the tests.
# Each sets up .venv on first use (python -m pip install -e ".[test]").

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test doctor weights reference clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/snakemake --cores 2

test: $(STAMP)
	$(BIN)/python -m pytest

# Retrains the detector and U-Net of every material (rules train_detector, train_unet; the
# config's recognition recipe) and ships the results as package data.
weights: $(STAMP)
	$(BIN)/snakemake --cores 2 --configfile config/config.yaml config/retrain.yaml -- weights
	cp results/weights/*.pt gsmtools/recognition/weights/

# The converged reference of the speed/accuracy trade (config/reference.yaml: hours; resumable;
# python bench/reference.py keeps each finished run in bench/results/reference_runs.json),
# in its own folder reference/, beside the demo's results.
reference: $(STAMP)
	$(BIN)/snakemake --cores 2 --directory reference --configfile config/reference.yaml

doctor: $(STAMP)
	$(BIN)/gsm doctor

clean:
	rm -rf results logs benchmarks .snakemake
