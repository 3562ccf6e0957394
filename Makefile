# minibots developer targets. `make help` lists them.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.DEFAULT_GOAL := help
.PHONY: help install demo test test-fast test-all lint bench reproduce reproduce-check defaults clean

help:  ## Show this help
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*## "}; {printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)  ## Create .venv and install minibots with the dev extra

demo: $(STAMP)  ## Train scenario a (8 runs, 20,000 episodes), print Table 2, draw two figures
	$(BIN)/minibots train --config configs/demo.yaml --out runs/demo --overwrite
	$(BIN)/minibots evaluate --run runs/demo --out runs/demo_table2.csv --overwrite
	$(BIN)/minibots plot curves runs/demo --out runs/demo_curves.png
	$(BIN)/minibots plot trajectories runs/demo --out runs/demo_trajectories.png

test: $(STAMP)  ## Run the test suite without the slow reproduction checks, one worker per core
	$(BIN)/pytest -m "not slow" -q -n auto

test-fast: $(STAMP)  ## The edit-run loop: every unit test and the quick kernel and cli ones (under a minute)
	$(BIN)/pytest -m "(unit or fast) and not slow" -q -n auto

test-all: $(STAMP)  ## Run every test, the slow reproduction checks included
	$(BIN)/pytest -q

lint: $(STAMP)  ## Check the code with ruff (configured in pyproject.toml)
	$(BIN)/ruff check .

bench: $(STAMP)  ## Throughput: training (scenario f, 20 runs x 2,000,000 episodes; surrogate 5,000), physics (1,000 robots), ode cell moves (256 robots)
	$(BIN)/minibots bench --surrogate-episodes 5000 --physics-robots 1000 --ode-robots 256

reproduce-check: $(STAMP)  ## Retrain one committed paper-budget run from its seed and compare it bit for bit (a few minutes)
	$(BIN)/pytest -q -m reproduce_check

reproduce: $(STAMP)  ## Regenerate experiments/results (quick profiles; PROFILE=paper for the paper's budgets)
	bash experiments/reproduce.sh

defaults: $(STAMP)  ## Regenerate configs/defaults.yaml from the typed config
	$(BIN)/minibots config --defaults > configs/defaults.yaml

clean:  ## Remove the virtual environment, caches and run directories
	rm -rf $(VENV) runs .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
