# One command sets everything up and runs the demo, one sets up and runs the tests.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCH  := $(VENV)/.bench-installed
DOCS   := $(VENV)/.docs-installed
WARM   := $(VENV)/.numba-warm
# the files of the compiled (numba) kernels and of their AOT build: the caches are keyed by them
KERNELS := dynamics/kernel.py dynamics/taylor.py dynamics/native.py planner/trajectories/kernels.py \
           planner/samples/spline_kernels.py planner/samples/jump_kernels.py planner/samples/csv_kernel.py

.PHONY: demo test docs benchmark clean browser figures warm

# one pip run installs the project with the test and docs extras (make test builds the site:
# a second `pip install -e` for the docs alone re-resolved and rebuilt the project, ~30 s).
# The stamp before the warm step: a warm stamp older than the install stamp made `make test`
# run the warm step a second time on every new checkout. compileall writes the bytecode of the
# project's modules, which Python does not write where PYTHONDONTWRITEBYTECODE is set (as on the
# project's machines): else every process (each pytest-xdist worker, each limit-check, Dask or
# pool process a test starts) compiles them again, 2-3 s for all of them at load 13.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,docs]'
	touch $(STAMP)
	$(PY) -m compileall -q dynamics planner models >/dev/null
	$(PY) -m planner.warm && touch $(WARM)

# numba's on-disk cache of every kernel the commands use, compiled once here (minutes on a new
# checkout, seconds when warm), then the same kernels compiled ahead of time (dynamics/native.py,
# gcc): the first limit-check afterwards imports no numba and compiles nothing. Again when a
# kernel file changed (numba's cache is keyed by the file's path, size and modification time, the
# AOT build by a hash of the file).
$(WARM): $(STAMP) $(KERNELS)
	$(PY) -m planner.warm
	touch $(WARM)

warm: $(WARM)

demo: $(STAMP) $(WARM)
	MPLBACKEND=Agg $(PY) examples/paper_experiment.py

# the README's figures: docs/paper_experiment.png (as make demo draws it into out/) and
# docs/ruckig_plan.png (the limit plot of the fastest Ruckig plan on lbr2)
figures: $(STAMP)
	MPLBACKEND=Agg $(PY) examples/paper_experiment.py --figure docs/paper_experiment.png
	MPLBACKEND=Agg $(VENV)/bin/limit-check plan --robot lbr2 --goal 2,2,2,2,2,2,2 --method ruckig \
	  --plot docs/ruckig_plan.png --quiet

test: $(STAMP) $(WARM) browser docs
	MPLBACKEND=Agg $(PY) -m pytest -q -n auto --durations=10

# the documentation site (docs/, mkdocs.yml) into build/site, warnings as errors; the docs extra
# (mkdocs-material, mkdocstrings) comes with the set-up above; a .venv set up before it had
# them gets them here, once; then the build needs no network
$(DOCS): $(STAMP)
	$(PY) -c "import mkdocs, material, mkdocstrings_handlers.python" 2>/dev/null || \
	  $(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,docs]'
	touch $(DOCS)

docs: $(DOCS)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# Debian's chromium for the browser tests (tests/test_motion_page.py): installed when
# missing (as root, or with sudo -n); where it cannot be, those tests are skipped and say so
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	{ SUDO=$$([ "$$(id -u)" = 0 ] || echo sudo -n); \
	  command -v apt-get >/dev/null 2>&1 && $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null; } || \
	echo "make browser: chromium could not be installed; the browser tests will be skipped"

# the optional Pinocchio comparison (pip package pin); the benchmark runs without it too
$(BENCH): $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,bench]' && touch $(BENCH) \
	  || echo "pin not installed: the benchmark runs without the Pinocchio loop"

benchmark: $(STAMP) $(WARM) $(BENCH)
	$(PY) examples/benchmark_startup.py
	$(PY) examples/benchmark_dynamics.py
	$(PY) examples/benchmark_plans.py
	$(PY) examples/benchmark_batch.py
	$(PY) examples/benchmark_logs.py
	$(PY) examples/benchmark_simulation.py --quick

clean:
	rm -rf $(VENV) build *.egg-info
