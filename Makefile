# The two commands a newcomer needs: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-dev

.PHONY: demo test lint wheel-check clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch from the local CPU build: a plain requirement would pull a multi-GB CUDA build
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

demo: $(STAMP)
	$(PY) -m marstta demo --out out/demo

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) scripts/check_imports.py

test: lint
	$(VENV)/bin/pytest -q

# Build the wheel, install it into a fresh venv and import the package from outside the repo
# (with the package data the board needs).
wheel-check: $(STAMP)
	rm -rf build/wheel-check && mkdir -p build/wheel-check
	$(PY) -m pip wheel -q --no-deps -w build/wheel-check .
	$(PYTHON) -m venv build/wheel-check/venv
	build/wheel-check/venv/bin/pip install -q build/wheel-check/marstta-*.whl
	cd build/wheel-check && venv/bin/python -c "import marstta, marstta.tta, marstta.planners, marstta.envs, marstta.board; from importlib.resources import files; assert all((files('marstta.board') / 'static' / f).is_file() for f in ('board.js', 'board.css')), 'no board viewer'; print('wheel ok', marstta.__version__)"

clean:
	rm -rf $(VENV) build dist *.egg-info out
