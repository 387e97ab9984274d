# Pipeline: derive -> codegen -> (check-generated) -> sim -> figures; bench, mcu, fuzz, test.
# Every target creates the virtual environment itself when it is missing.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell cat requirements.txt | md5sum | cut -c1-12)
export PYTHONPATH := $(CURDIR)
export PYTHONHASHSEED := 0
# Byte-compiled modules kept, in build/pycache: an environment that turns them off
# (PYTHONDONTWRITEBYTECODE) makes every Python process compile SymPy, SciPy, ... again,
# about 2 s apiece here.
unexport PYTHONDONTWRITEBYTECODE
export PYTHONPYCACHEPREFIX := $(CURDIR)/build/pycache

.PHONY: all derivation model harness-build products venv sysdeps derive codegen check-generated sim figures bench mcu pil fuzz studies test clean

# Two chains side by side: the derivation (the model, built or loaded from build/cache
# keyed by the hash of derive/, then codegen and the equation checks) and the products (the
# C simulator and batch driver, the runs of Sec. 6, the figures), which use the committed
# generated C.  When codegen changed that C (or the MuJoCo models), the runs and figures are
# made again on the new files, so the products are always those of the generated C.
GENERATED_DIGEST = find generated_c robots -type f -print0 | sort -z | xargs -0 md5sum | md5sum
all: venv
	@mkdir -p build && $(GENERATED_DIGEST) > build/generated.digest
	@$(MAKE) --no-print-directory -j2 --output-sync=target derivation products
	@$(GENERATED_DIGEST) | cmp -s - build/generated.digest || { \
	  echo "make all: codegen changed generated_c/ or robots/: sim and figures again on the new files"; \
	  $(MAKE) --no-print-directory sim figures; }

derivation: venv
	@$(MAKE) --no-print-directory model
	@$(MAKE) --no-print-directory codegen
	@$(MAKE) --no-print-directory derive

harness-build: venv
	$(PY) -m harness build

model: venv
	$(PY) -m derive.model

products: venv
	@$(MAKE) --no-print-directory harness-build
	@$(MAKE) --no-print-directory sim
	@$(MAKE) --no-print-directory figures

# uv installs the pinned requirements in a few seconds (pip takes ~40 s here); pip is the
# fallback when uv cannot be installed or cannot reach the index.  The venv is made without
# pip (its ensurepip takes 4 s here) and uv put in by the interpreter's own pip
# (pip --python); without such a pip, ensurepip after all.  uv writes no byte code (pip
# would): the modules every step imports are compiled next, in two processes at once, into
# build/pycache (5 s that the first Python process of a clone would otherwise spend alone).
UV_VERSION := 0.13.8
PIP_FLAGS := -q --disable-pip-version-check
venv: $(STAMP)
$(STAMP): requirements.txt
	@test -x $(PY) || $(PYTHON) -m venv --without-pip $(VENV)
	@{ { $(PYTHON) -m pip --python $(PY) install $(PIP_FLAGS) uv==$(UV_VERSION) 2>/dev/null || \
	     { $(PY) -m ensurepip >/dev/null && $(PY) -m pip install $(PIP_FLAGS) uv==$(UV_VERSION); }; } && \
	   $(PY) -m uv pip install -q --python $(PY) -r requirements.txt; } || \
	 { $(PY) -m ensurepip >/dev/null; $(PY) -m pip install $(PIP_FLAGS) -r requirements.txt; }
	@{ $(PY) -c "import sympy, sympy.utilities.lambdify" & \
	   $(PY) -c "import numpy, scipy.integrate, casadi, matplotlib.pyplot" & wait; } >/dev/null 2>&1 || true
	@rm -f $(VENV)/.installed-*; touch $@

# Debian packages for the cross build, the emulator, clang/libFuzzer and cppcheck.
sysdeps:
	@bash tools/sysdeps.sh

derive: venv
	$(PY) -m derive

codegen: venv
	$(PY) -m codegen --out generated_c
	$(PY) -m robots --out robots

check-generated: venv
	$(PY) -m codegen --check generated_c
	$(PY) -m robots --check robots

sim: venv
	$(PY) -m harness sim

figures: venv
	$(PY) -m harness figures

mcu: venv sysdeps
	$(PY) -m codegen.mcu

# Processor-in-the-loop: the float controller on QEMU mps2-an386 in closed loop with the
# host plant (circle and forward parking, PIL_SECONDS each at 1 ms), against the host float run.
PIL_SECONDS ?= 10
pil: venv sysdeps
	$(PY) -m harness.pil --t-end $(PIL_SECONDS)

# Benchmarks (measurements of the code) -> build/bench, docs/benchmarks.md (~3-5 min).
bench: venv sysdeps
	$(PY) -m bench

# The shipped studies on a LocalCluster (127.0.0.1) -> build/studies/*.parquet, then
# docs/studies.md and its figures.  STUDY_CASES scales the posture grid (default 100000).
STUDY_CASES ?= 100000
studies: venv
	$(PY) -m studies run posture --cases $(STUDY_CASES) --controllers exact:park
	$(PY) -m studies run posture --cases 1000
	$(PY) -m studies run posture_hold
	$(PY) -m studies run posture_goals --cases 500
	$(PY) -m studies run mismatch --cases 10000 --rel 0.2
	$(PY) -m studies run mismatch --cases 10000 --rel 0.3
	$(PY) -m studies run mismatch_period --rel 0.2
	$(PY) -m studies run mismatch_period --rel 0.3
	$(PY) -m studies run mismatch_lemniscate --cases 500
	$(PY) -m studies run mismatch_tangent --cases 500
	$(PY) -m studies run saturation
	$(PY) -m studies run noise
	$(PY) -m studies run posture_mujoco
	$(PY) -m studies run mismatch_mujoco
	$(PY) -m studies run posture_limited_paper
	$(PY) -m studies run posture_limited_burger
	$(PY) -m studies run posture_limited_paper_mu03
	$(PY) -m studies run posture_limited_burger_mu03
	$(PY) -m studies run mismatch_track_mujoco
	$(PY) -m studies run saturation_track
	$(PY) -m studies run saturation_track_lemniscate
	$(PY) -m studies report

# libFuzzer + ASan + UBSan over every generated entry point, bounded time; corpus bench/corpus.
FUZZ_SECONDS ?= 60
fuzz: venv sysdeps
	$(PY) -m bench.fuzz --seconds $(FUZZ_SECONDS)

# pytest on PYTEST_JOBS processes (pytest-xdist; whole test files per process, so module
# fixtures are built once); PYTEST_JOBS=0 runs in this process.  The Cortex-M4F build and
# its QEMU run are tests/test_mcu.py's (the same codegen.mcu.build as `make mcu`).
PYTEST_JOBS ?= 2
test: venv sysdeps
	$(MAKE) --no-print-directory check-generated
	$(PY) -m pytest $(if $(filter 0,$(PYTEST_JOBS)),,-n $(PYTEST_JOBS) --dist loadfile --no-loadscope-reorder)

clean:
	rm -rf build
