# Two commands on a fresh machine:  `make run` (the main job on the embedded default)  and  `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= runs/default

.PHONY: setup run test test-all

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	# The CPU build of torch (an unpinned torch pulls a multi-GB CUDA build); never torchvision.
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e ".[all]"
	# nuscenes-devkit pins numpy<2 but works with numpy 2: its dependencies come from the [nuscenes] extra.
	$(BIN)/pip install -q --no-deps nuscenes-devkit==1.2.0
	touch $@

setup: $(BIN)/.installed

run: setup
	$(BIN)/star-vlm run --out $(OUT)

test: setup
	$(BIN)/pytest -q

test-all: setup
	$(BIN)/pytest -q -m ""
