# crawler_ros from nothing: a venv with the pinned ROS 2 Jazzy wheels, then a colcon build into
# ./install. `make demo` and `make test` do all of it first; reruns are quick.

PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV := .venv
# Keyed on requirements.txt: the venv is (re)installed only when the pins change.
STAMP := $(VENV)/.requirements.stamp

.PHONY: setup test system demo soak stress paper mutate sweep-bench table2 design-check clean

setup: $(STAMP)
	$(VENV)/bin/colcon --log-base log build --paths . --build-base build --install-base install
	@# ament_python puts every executable in lib/crawler_ros (where `ros2 run` looks); only
	@# `crawler` belongs on PATH, so env.sh adds a bin/ that holds just it.
	mkdir -p install/crawler_ros/bin
	ln -sfn ../lib/crawler_ros/crawler install/crawler_ros/bin/crawler
	@# Compile the kernel into the installed package's numba cache now, so that no node
	@# compiles it at start-up (from install/: `-m` would put the source tree first). numba
	@# compiles in one thread: its two parts in two processes at once, then all from the cache.
	. ./env.sh && cd install && { python -m crawler_ros.core.kernel single & single=$$!; \
	  python -m crawler_ros.core.kernel rows; rows=$$?; wait $$single && test $$rows = 0; } \
	  && python -m crawler_ros.core.kernel

$(STAMP): requirements.txt
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	@# --no-compile: byte-compiling every installed module costs ~40 s of a fresh set-up; the
	@# modules that run are compiled on first import instead.
	$(VENV)/bin/pip install --disable-pip-version-check -q --no-compile -r requirements.txt
	@# The wheels install package.xml files under .venv/share: keep colcon from crawling them.
	touch $(VENV)/COLCON_IGNORE
	touch $@

# The tests import crawler_ros from install/ (PYTHONPATH from env.sh), never from the source
# tree: test/conftest.py drops the repo root (which `python -m` puts first on sys.path) and
# pytest.ini's --import-mode=importlib keeps pytest from adding any directory of its own.
# Two workers (pytest-xdist), a file each at a time (--dist loadfile: a module's fixtures are
# made once); each worker claims a ROS domain of its own (test/conftest.py).
test: setup
	. ./env.sh && python -m pytest test -q -n 2 --dist loadfile

# Not part of `make test` (which runs three of them in real time): test_system with every
# stroke family through `crawler run` in real time as well as in fast mode.
system: setup
	. ./env.sh && CRAWLER_SYSTEM=full python -m pytest test/test_system.py -q

# The main job: the four nodes as processes on the default config, five cycles in real time,
# the per-cycle table against the paper, and the bag they leave under bags/.
demo: setup
	. ./env.sh && crawler run --params config/crawler.yaml --cycles 5

# Not part of `make test`: the designer against the paper's families on all 20 seeded problems
# (make test runs the first 2), and the table of docs/design.md.
design-check: setup
	. ./env.sh && CRAWLER_DESIGN_CASES=20 python -m pytest test/test_design.py -q -k never_worse
	. ./env.sh && python scripts/design_table.py

# Not part of `make test`: re-make docs/paper/ (the paper by simulation, a few minutes).
paper: setup
	. ./env.sh && crawler paper --out docs/paper --json

# Not part of `make test`: an hour at 1 kHz with memory sampled (SOAK_MINUTES=10 for short).
SOAK_MINUTES ?= 60
soak: setup
	. ./env.sh && python scripts/soak.py --minutes $(SOAK_MINUTES)

# Not part of `make test`: fast-mode and real-time runs under a busy loop per core, a second
# crawler, a stalling disk and a SIGSTOPped recorder; fails if any bag misses a sample
# (about 40 min for the default 30 fast + 5 real-time runs; STRESS_ARGS='--fast-runs 5').
STRESS_ARGS ?=
stress: setup
	. ./env.sh && python scripts/stress.py $(STRESS_ARGS)

# Not part of `make test`: the core's results perturbed by 1e-11 and 1e-6 (displacement,
# velocity, identified coefficients), one at a time, through scripts/mutate/sitecustomize.py
# on PYTHONPATH (this target only); which test files catch each (docs/testing.md). About an
# hour on a quiet machine; MUTATE_ARGS='--files test/test_theory.py --kinds displacement'.
MUTATE_ARGS ?=
mutate: setup
	. ./env.sh && python scripts/mutate.py $(MUTATE_ARGS)

# Not part of `make test`: the 10^6-point map at N = 10 (sweeps/map_1e6.yaml) on a LocalCluster
# of one worker per core; the last line gives the time in all (docs/benchmarks.md, Sweeps).
SWEEP_OUT ?= /tmp/crawler-sweep-map-1e6.zarr
sweep-bench: setup
	rm -rf $(SWEEP_OUT)
	. ./env.sh && crawler sweep sweeps/map_1e6.yaml --out $(SWEEP_OUT)

# Not part of `make test` (it runs a 20 x 19 x 6 grid): sweeps/table2.yaml as it is (59 400
# square waves at N = 40, on a LocalCluster) against the paper's Table 2 and closed forms.
table2: setup
	. ./env.sh && CRAWLER_TABLE2=full python -m pytest test/test_sweep_table2.py -q

# Everything `make setup` made, the venv included.
clean:
	rm -rf $(VENV) build install log .pytest_cache
