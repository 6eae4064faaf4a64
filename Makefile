# flexaxis: `make demo` runs the main job, `make test` runs the whole suite.
# Both create .venv on first use and install the pinned lock file plus the
# three packages (editable).

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
PKGS   := src/flexaxis_msgs_py src/flexaxis_planner src/flexaxis_sim
PKG_FILES := $(foreach p,$(PKGS),$(p)/setup.py $(p)/setup.cfg $(p)/package.xml)

.PHONY: demo test test-core test-graph test-variants bench soak clean

# DDS on this host only, in a domain of its own unless the caller chose one;
# single-threaded BLAS (small matrices, 2 cores).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= $(shell echo $$(( $$$$ % 90 + 10 )))
export OPENBLAS_NUM_THREADS ?= 1

$(STAMP): requirements.lock $(PKG_FILES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps $(foreach p,$(PKGS),-e $(p))
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/flexaxis demo

test: $(STAMP)
	$(PY) -m pytest test

test-core: $(STAMP)
	$(PY) -m pytest test -m "not graph"

test-graph: $(STAMP)
	$(PY) -m pytest test -m graph

# The non-graph suite under other OpenBLAS core types and without numpy's AVX2/FMA3 and AVX-512 kernels.
test-variants: $(STAMP)
	PYTHON=$(PY) bash test/platform_variants.sh

bench: $(STAMP)
	$(PY) bench/run_all.py

# An hour of hostile, preempting, retuning use beside a CPU hog, judged from the recording.
soak: $(STAMP)
	$(PY) bench/soak.py

clean:
	rm -rf $(VENV) build install log .pytest_cache
