# Everything installs into .venv in the repo; `make demo` and `make test` create or reuse it.
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.skillforge-installed
export MUJOCO_GL ?= egl

.PHONY: install demo test lint bench clean-venv

$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	@# The CPU build of torch 2.13.0 where the machine has it; a bare `torch` may pull a multi-GB CUDA build.
	$(PY) -m pip install -q torch==2.13.0 || echo "torch==2.13.0 not available here; pip will choose a torch>=2.4"
	@# constraints.txt: the dependency versions the tests and the shipped tables were measured with
	$(PY) -m pip install -q -e '.[dev]' -c constraints.txt
	@touch $(STAMP)

install: $(STAMP)

demo: install
	@$(VENV)/bin/skillforge run task=reach learner=scripted run.episodes=3 run.root=runs

test: install
	$(PY) -m pytest -q

lint: install
	$(VENV)/bin/ruff check skillforge robots tasks plugins tests benchmarks

bench: install
	$(PY) benchmarks/bench_render.py
	$(PY) benchmarks/bench_kinematics.py

clean-venv:
	rm -rf $(VENV)
