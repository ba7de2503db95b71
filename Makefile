# Every target uses the project's virtual environment in .venv (created by `make install`).
VENV         := .venv
PY           := $(VENV)/bin/python
STAMP        := $(VENV)/.installed
PYTHON3      ?= python3
TEST_TIMEOUT ?= 900
# The suite's processes (pytest-xdist; one test file stays on one process, so its module fixtures are built
# once). Most tests are XLA compilation, which keeps one core busy (about 1.2 cores measured), so two
# processes on the 2-core CI machine nearly halve the run; TEST_WORKERS=0 runs it in this process.
TEST_WORKERS ?= 2
# XLA's LLVM back end without its optimisation passes, for the tests only: the suite is mostly XLA compiling
# MJX episodes once each, and the passes cost more there than the slower code they save (BENCHMARKS.md,
# "The test suite's compile time": 822 -> 767 s for three compile-heavy files). Where the installed XLA does
# not know these flags the suite runs without them (and says so). TEST_XLA_FLAGS= : XLA's defaults.
TEST_XLA_FLAGS ?= --xla_backend_optimization_level=0 --xla_llvm_disable_expensive_passes=true
# Extra arguments for the bench and the main job, e.g. `make bench-physics ARGS="--model humanoid 128"`.
ARGS         ?=

.PHONY: install test bench-physics train sweep figures video clean \
	slope-sweep velocity cot limits pushes robustness report slope-sweep-quick velocity-quick cot-quick limits-quick \
	pushes-quick robustness-quick report-quick bench-throughput baselines baselines-quick targets targets-quick shift-sweep shift-sweep-quick

install: $(STAMP)

# Re-runs only when pyproject.toml changes or the environment is missing.
$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[test]'
	@touch $@

# pytest's exit code 5 (no tests collected) is a failure too.
test: $(STAMP)
	@flags="$(TEST_XLA_FLAGS)"; \
	if [ -n "$$flags" ] && ! XLA_FLAGS="$${XLA_FLAGS:-} $$flags" $(PY) -c 'import jax.numpy as j; j.zeros(1).block_until_ready()' >/dev/null 2>&1; then \
	  echo "make test: this XLA refuses TEST_XLA_FLAGS ($$flags); running the tests without them" >&2; flags=; fi; \
	XLA_FLAGS="$${XLA_FLAGS:-} $$flags" $(PY) -m pytest -q tests --timeout=$(TEST_TIMEOUT) --durations=25 -n $(TEST_WORKERS) --dist loadfile; rc=$$?; \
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

# A seed sweep: one training run per seed of SEEDS for TASK (smoke preset on a CPU unless ARGS says
# otherwise, e.g. ARGS="--preset full --max-minutes 4" on a GPU), then their curves in one SVG.
TASK      ?= slope
SEEDS     ?= 0 1 2
SWEEP_DIR ?= runs/sweep-$(TASK)-$(shell date -u +%Y%m%dT%H%M%SZ)
sweep: $(STAMP)
	@set -e; for seed in $(SEEDS); do \
	  $(PY) -m mjx_digit.train --task $(TASK) --seed $$seed --run-dir $(SWEEP_DIR)/seed$$seed $(ARGS); \
	done
	$(PY) experiments/plot_training.py $(foreach seed,$(SEEDS),$(SWEEP_DIR)/seed$(seed)/metrics.csv) --out $(SWEEP_DIR)/curves.png

# The training curves of the committed policies (README "Trained policies"): stair and command (and the
# earlier slope run) from the H200 run of the three, slope from its run alone on an H100.
figures: $(STAMP)
	$(PY) experiments/plot_training.py experiments/results/h200_train_all/slope_metrics.csv \
	  experiments/results/h200_train_all/stair_metrics.csv experiments/results/h200_train_all/command_metrics.csv \
	  --out experiments/media/training_h200.png
	$(PY) experiments/plot_training.py experiments/results/h100_slope/slope_metrics.csv \
	  --out experiments/media/training_h100_slope.png
	$(PY) experiments/plot_training.py experiments/results/retrain_h100/slope_rand_metrics.csv \
	  experiments/results/retrain_h100/stair_rand_metrics.csv experiments/results/retrain_h100/command_rand_metrics.csv \
	  experiments/results/retrain_h100/slope_fixed_metrics.csv experiments/results/retrain_h100/slope_dense_fixed_metrics.csv \
	  --out experiments/media/training_h100_retrain.png

# A video of one native MuJoCo episode (README "Videos"); ARGS replaces the default, e.g.
# `make video ARGS="--policy hand-tuned-stair --terrain stairs:0.4,0.085 --out runs/videos/stairs.mp4"`.
# Installs the `video` extra if imageio is missing and, for the default MUJOCO_GL=osmesa, libosmesa6 with
# apt-get if OSMesa is missing and we are root.
VIDEO_DEFAULT = --policy hand-tuned-slope --terrain flat --seconds 10 --out runs/videos/walk.mp4 --snapshot runs/videos/walk.png
video: $(STAMP)
	@$(PY) -c 'import imageio, imageio_ffmpeg' 2>/dev/null || $(PY) -m pip install -q -e '.[video]'
	@if [ "$${MUJOCO_GL:-osmesa}" = osmesa ] && \
	    ! $(PY) -c 'import ctypes.util, sys; sys.exit(ctypes.util.find_library("OSMesa") is None)'; then \
	  if [ "$$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q libosmesa6; \
	  else \
	    echo "make video: OSMesa is missing: run 'apt-get install -y libosmesa6' as root, or set MUJOCO_GL=egl on a GPU machine" >&2; \
	    exit 1; \
	  fi; \
	fi
	$(PY) -m mjx_digit.render $(or $(ARGS),$(VIDEO_DEFAULT))

# Section V of the paper on the committed policies (experiments/results/<name>/, REPORT.md). The full
# runs play MJX and native MuJoCo side by side (BACKEND=both: a GPU job, minutes; see README "Section V");
# the *-quick variants play a few short native episodes on a CPU into <name>-quick/.
BACKEND ?= both
WORKERS ?= $(shell nproc)
EXP_ARGS = --backend $(BACKEND) --workers $(WORKERS) $(ARGS)
QUICK_ARGS = --quick --backend mujoco --workers $(WORKERS) $(ARGS)
slope-sweep: $(STAMP)
	$(PY) experiments/sweeps.py slope-sweep $(EXP_ARGS)
velocity: $(STAMP)
	$(PY) experiments/sweeps.py velocity $(EXP_ARGS)
cot: $(STAMP)
	$(PY) experiments/sweeps.py cot $(EXP_ARGS)
limits: $(STAMP)
	$(PY) experiments/limits.py $(EXP_ARGS)
pushes: $(STAMP)
	$(PY) experiments/pushes.py recovery $(EXP_ARGS)
	$(PY) experiments/pushes.py phase $(EXP_ARGS)
	$(PY) experiments/pushes.py portrait $(EXP_ARGS)
	$(PY) experiments/pushes.py stair-actions $(EXP_ARGS)
robustness: $(STAMP)
	$(PY) experiments/robustness.py $(EXP_ARGS)
# issue 15's targets table (native only): measures the torso bands and pushes, reads limits/, cot/, robustness/
# and, beside it, where on a stair's tread pi_stair's pelvis leaves the height band (stair_bands.py)
targets: $(STAMP)
	$(PY) experiments/targets.py --workers $(WORKERS) $(ARGS)
	$(PY) experiments/stair_bands.py --workers $(WORKERS)
targets-quick: $(STAMP)
	$(PY) experiments/targets.py --quick --workers $(WORKERS) $(ARGS)
	$(PY) experiments/stair_bands.py --quick --workers $(WORKERS)
# issue 15: success and distance against the size of a dynamics shift (mass, friction, delay); the mask
# claim with ARGS="--policies masked=PATH,dense=PATH"
shift-sweep: $(STAMP)
	$(PY) experiments/shift_sweep.py $(EXP_ARGS)
shift-sweep-quick: $(STAMP)
	$(PY) experiments/shift_sweep.py $(QUICK_ARGS)
report: slope-sweep velocity cot limits pushes
	$(PY) experiments/report.py
slope-sweep-quick: $(STAMP)
	$(PY) experiments/sweeps.py slope-sweep $(QUICK_ARGS)
velocity-quick: $(STAMP)
	$(PY) experiments/sweeps.py velocity $(QUICK_ARGS)
cot-quick: $(STAMP)
	$(PY) experiments/sweeps.py cot $(QUICK_ARGS)
limits-quick: $(STAMP)
	$(PY) experiments/limits.py $(QUICK_ARGS)
pushes-quick: $(STAMP)
	$(PY) experiments/pushes.py recovery $(QUICK_ARGS)
	$(PY) experiments/pushes.py phase $(QUICK_ARGS)
	$(PY) experiments/pushes.py portrait $(QUICK_ARGS)
	$(PY) experiments/pushes.py stair-actions $(QUICK_ARGS)
robustness-quick: $(STAMP)
	$(PY) experiments/robustness.py $(QUICK_ARGS)
# issue 17: PPO (joint-space MLP) and brax's ARS beside ours: trainings (one GPU, MINUTES each), then the
# slope sweep and cost of transport of every trained policy (experiments/baselines.py)
MINUTES ?= 7.5
baselines: $(STAMP)
	$(PY) experiments/baselines.py all --minutes $(MINUTES) $(EXP_ARGS)
baselines-quick: $(STAMP)
	$(PY) experiments/baselines.py all $(QUICK_ARGS)
report-quick: slope-sweep-quick velocity-quick cot-quick limits-quick pushes-quick
	$(PY) experiments/report.py

# issue 14's throughput figures (a GPU job; see experiments/bench_throughput.py for CPU-sized options)
bench-throughput: $(STAMP)
	$(PY) experiments/bench_throughput.py $(ARGS)

clean:
	rm -rf .jax_cache .pytest_cache build *.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
