# railprof: `make test` and `make demo` work on a fresh clone; nothing to do by hand.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.railprof-installed
# ROS 2 interface package built with cmake into the venv (scripts/build_msgs.py keeps it current)
MSGS_STAMP := $(VENV)/.railprof-msgs.stamp
MSGS_SRC   := $(wildcard msg_defs/railprof_msgs/*/*.msg msg_defs/railprof_msgs/*/*.srv \
                msg_defs/railprof_msgs/*/*.action) msg_defs/railprof_msgs/CMakeLists.txt \
                msg_defs/railprof_msgs/package.xml scripts/build_msgs.py
# the ROS wheels' .pth re-executes Python once with LD_LIBRARY_PATH set, unless this guard is set
unexport _ROS_WHEELS_BOOTSTRAP_COMPLETE

.PHONY: test demo bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,ros]'
	touch $(STAMP)

$(MSGS_STAMP): $(STAMP) $(MSGS_SRC)
	$(PY) scripts/build_msgs.py

# all tests on TEST_WORKERS pytest-xdist workers (tests sharing a costly fixture are grouped onto one
# worker, the long groups sent first: tests/conftest.py), then the kernels' once more with every
# array access checked (own numba cache: the flag is not part of its key)
TEST_WORKERS ?= 2
test: $(STAMP) $(MSGS_STAMP)
	RAILPROF_REQUIRE_ROS=1 $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder
	NUMBA_BOUNDSCHECK=1 NUMBA_CACHE_DIR=$(VENV)/numba-boundscheck $(PY) -m pytest -q tests/test_kernel_bounds.py

demo: $(STAMP) $(MSGS_STAMP)
	$(VENV)/bin/railprof advise --out out

bench: $(STAMP)
	$(PY) benchmarks/contact_table.py

clean:
	rm -rf out .pytest_cache
