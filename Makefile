# make train  — install if needed, run the main job (CLGM multitask gaze network, experiment=clgm_synthetic, on the embedded synthetic default)
# make test   — install if needed, lint (ruff, the import-linter contract of pyproject.toml), then the test suite (CPU, tiny data; slow full-size tests excluded)
# make bench  — speed benchmarks, results in outputs/bench/*.json, one summary table of every target; exit 1 when one is missed
# make results — rerun every table of docs/RESULTS.md (ARGS=--quick: CI sizes; ARGS="--only TABLE", "--render-only")
# make fuzz   — atheris coverage-guided fuzzing of every reader, FUZZ_SECONDS per target, outputs/fuzz/
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.nodgaze-installed
ARGS ?=
FUZZ_SECONDS ?= 60

.PHONY: install train test test-all bench results clean fuzz

$(STAMP): pyproject.toml scripts/install.sh
	VENV=$(VENV) bash scripts/install.sh
	@touch $(STAMP)

install: $(STAMP)

train: $(STAMP)
	$(PY) train.py $(ARGS)

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/lint-imports --no-cache
	$(PY) -m pytest -q $(ARGS)

test-all: $(STAMP)
	$(PY) -m pytest -q -m "" $(ARGS)

bench: $(STAMP)
	$(PY) benchmarks/run.py $(ARGS)

results: $(STAMP)
	$(PY) -m nodgaze.report results $(ARGS)

fuzz: $(STAMP)
	$(PY) -c "import atheris" 2>/dev/null || $(PY) -m pip install -q -e '.[test,fuzz]'
	$(PY) fuzz/run.py --seconds $(FUZZ_SECONDS) $(ARGS)

clean:
	rm -rf outputs/*/ .pytest_cache
