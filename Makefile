# walker: two commands do all set-up on a fresh machine, `make demo` and `make test`.
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export MUJOCO_GL ?= egl
export LP_NUM_THREADS ?= 1

.PHONY: install native test demo bench lint clean

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

# the compiled IK and servo stage (native/ -> walker/_native*.so) against the venv's Pinocchio, Eigen, ProxQP and
# pybind11 (docs/native.md); each source recompiled only when it, a header it includes or a dependency changed
NATIVE_JOBS ?= $(shell nproc 2>/dev/null || echo 2)
native: $(STAMP)
	$(MAKE) --no-print-directory -j$(NATIVE_JOBS) -f native/Makefile PY=$(PY)

test: native
	$(PY) -m pytest -q -n auto

demo: native
	$(PY) -m walker lipm fig2 --out results/paper
	$(PY) -m walker lipm fig3 --out results/paper
	$(PY) -m walker push --scenario paper-push --compare --out results/push/paper-push
	$(PY) -m walker push --scenario largest-push --compare --out results/push/largest-push
	$(PY) -m walker push --scenario lateral-single-support --compare --out results/push/lateral-single-support
	$(PY) -m walker push-report results/push

bench: native
	$(PY) -m walker bench --out results/bench.md

lint: $(STAMP)
	$(PY) -m ruff check walker tests experiments native/flags.py
	$(PY) -m ruff format --check walker tests native/flags.py
	$(PY) -m mypy walker

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache build/native walker/_native*.so
