# Two commands on a fresh machine:
#   make demo   create .venv, install everything, run the main job on tasks/lever.yaml
#               (compile, train a quick policy, evaluate it, run one episode)
#   make test   create .venv if needed, run the test suite
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
TASK ?= tasks/lever.yaml
POLICY = build/$(basename $(notdir $(TASK)))/policy-seed0-quick/policy.zip

.PHONY: demo test install lint schema clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	$(BIN)/python -m reactdsl.control.daqp_source
	touch $@

install: $(BIN)/.installed

demo: install
	$(BIN)/reactdsl validate tasks/*.yaml
	$(BIN)/reactdsl info $(TASK)
	$(BIN)/reactdsl compile $(TASK)
	$(BIN)/reactdsl graph $(TASK) -o build/$(basename $(notdir $(TASK)))/graph.png
	$(BIN)/reactdsl train $(TASK) --quick
	$(BIN)/reactdsl evaluate $(TASK) --policy $(POLICY) --trials 100
	$(BIN)/reactdsl run $(TASK) --policy $(POLICY) --seed 0

test: install
	$(BIN)/python -m pytest -q

lint: install
	$(BIN)/ruff check reactdsl tests

schema: install
	$(BIN)/reactdsl schema -o schemas/task.schema.json

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
