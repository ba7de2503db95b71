# Every target uses the project's virtual environment in .venv (created by `make install`).
VENV         := .venv
PY           := $(VENV)/bin/python
STAMP        := $(VENV)/.installed
PYTHON3      ?= python3
TEST_TIMEOUT ?= 900
# Extra arguments for the bench and the main job, e.g. `make bench-physics ARGS="--model humanoid 128"`.
ARGS         ?=

.PHONY: install test bench-physics train clean

install: $(STAMP)

# Re-runs only when pyproject.toml changes or the environment is missing.
$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[test]'
	@touch $@

# pytest's exit code 5 (no tests collected) is a failure too.
test: $(STAMP)
	@$(PY) -m pytest -q tests --timeout=$(TEST_TIMEOUT); rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests (exit code 5): failing" >&2; fi; \
	exit $$rc

bench-physics: $(STAMP)
	$(PY) experiments/bench_physics.py $(ARGS)

# The main job: the README's first command runs this recipe. By default a smoke training of the slope
# policy (a few minutes on a 2-core CPU) in a new run directory each time, so that it can be re-run;
# ARGS replaces the default, e.g. `make train ARGS="--task slope --preset default"`.
TRAIN_DEFAULT = --task slope --preset smoke --run-dir runs/make-train-$(shell date -u +%Y%m%dT%H%M%SZ)
train: $(STAMP)
	$(PY) -m mjx_digit.train $(or $(ARGS),$(TRAIN_DEFAULT))

clean:
	rm -rf .jax_cache .pytest_cache build *.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
