# lg_ros: set-up, interface build, install, tests and the main job.
# `make run` and `make test` each do the whole set-up on a fresh clone.

PYTHON ?= python3
VENV   := $(abspath .venv)
BIN    := $(VENV)/bin
BUILD  := $(abspath build)

# The ROS 2 wheels live in the venv: ament_index and cmake find packages there.
export AMENT_PREFIX_PATH := $(VENV)
export CMAKE_PREFIX_PATH := $(VENV)
export PATH := $(BIN):$(PATH)

MSG_SOURCES := $(shell find msg_defs -type f 2>/dev/null)

.PHONY: all venv interfaces install node run test bench clean

all: install

$(VENV)/.deps-stamp: requirements.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	touch $@

venv: $(VENV)/.deps-stamp

# lg_interfaces: an ament_cmake package built from the wheels' rosidl generators.
$(VENV)/.interfaces-stamp: $(VENV)/.deps-stamp $(MSG_SOURCES)
	@if [ -f msg_defs/CMakeLists.txt ]; then \
	  cmake -S msg_defs -B $(BUILD)/lg_interfaces -DCMAKE_INSTALL_PREFIX=$(VENV) \
	    -DPython3_EXECUTABLE=$(BIN)/python -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release >/dev/null && \
	  cmake --build $(BUILD)/lg_interfaces -j2 >/dev/null && \
	  cmake --install $(BUILD)/lg_interfaces >/dev/null; \
	fi
	touch $@

interfaces: $(VENV)/.interfaces-stamp

# lg_ros is installed the way colcon does it, so lib/lg_ros/<exe> and the ament index exist.
install: interfaces
	rm -rf $(BUILD)/lib
	$(BIN)/python setup.py --quiet build --build-base $(BUILD) install --prefix $(VENV) \
	  --single-version-externally-managed --record $(VENV)/lg_ros-files.txt >/dev/null
	ln -sf ../lib/lg_ros/lg $(BIN)/lg
	$(BIN)/python -P -c '$(WARM_UP)'

# numba caches the compiled model beside the sources it came from, so the installed copy
# (which lg and the nodes run; -P keeps the working directory off sys.path) and the source
# tree (which the tests import) are compiled each once, ahead of their first drop.
WARM_UP := from lg_ros.model import warm_up; import lg_ros; \
  print(f"drop model compiled (numba cache) in {warm_up():.0f} s for {lg_ros.__path__[0]}")

# npm packages of the browser and Foxglove-client tests (package.json + package-lock.json),
# installed exactly as locked into build/node/node_modules; no install scripts are needed
# (Chromium ships inside @sparticuz/chromium and unpacks itself on first launch).
NODE_DIR := $(BUILD)/node

$(NODE_DIR)/.npm-stamp: package.json package-lock.json
	mkdir -p $(NODE_DIR)
	cp package.json package-lock.json $(NODE_DIR)/
	cd $(NODE_DIR) && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error
	touch $@

node: $(NODE_DIR)/.npm-stamp

# The run's name is fixed once per make invocation, so the report finds the run's own bag.
RUN_NAME := $(or $(RUN_NAME),run-$(shell date +%Y%m%d-%H%M%S))

run: install node
	$(BIN)/lg drop --plot bags/$(RUN_NAME)-baseline_drop.png --csv bags/$(RUN_NAME)-baseline_drop.csv
	@echo "$(BIN)/lg pipeline --config config/pipeline.yaml --run-name $(RUN_NAME)"; \
	  start=$$(date +%s); \
	  $(BIN)/lg pipeline --config config/pipeline.yaml --run-name $(RUN_NAME) || exit $$?; \
	  echo "make run: the pipeline part took $$(( $$(date +%s) - start )) s (wall time)"
	$(BIN)/lg calibrate --gear config/gears/nasa_tmx3561.yaml \
	  --tests config/drop_tests/nasa_tmx3561.yaml --train 1.22,1.83 --model two_mass \
	  --out bags/$(RUN_NAME)-nasa_tmx3561_calibrated.yaml --report out/reports/$(RUN_NAME)/validation
	$(BIN)/lg report bags/$(RUN_NAME)

# The tests that assert wall times, heartbeats or hang detection (marked serial) run alone,
# after the rest has run on two workers (tests/conftest.py).
test: install node
	$(BIN)/python -c '$(WARM_UP)'
	$(BIN)/python -m pytest -n 2 --dist loadfile --no-loadscope-reorder -m 'not serial'
	$(BIN)/python -m pytest -m serial

bench: install
	for b in bench/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(BUILD) *.egg-info
