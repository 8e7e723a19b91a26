# One command sets everything up and runs the demo, one sets up and runs the tests.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCH  := $(VENV)/.bench-installed

.PHONY: demo test benchmark clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(PY) examples/paper_experiment.py

test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -q

# the optional Pinocchio comparison (pip package pin); the benchmark runs without it too
$(BENCH): $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,bench]' && touch $(BENCH) \
	  || echo "pin not installed: the benchmark runs without the Pinocchio loop"

benchmark: $(STAMP) $(BENCH)
	$(PY) examples/benchmark_dynamics.py

clean:
	rm -rf $(VENV) build *.egg-info
