# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test bench clean reference

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/foma run scenarios/library/broadside_105mm_8x8.yaml --out out/broadside_105mm_8x8 --report

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q -n 2

# the generated references: JSON Schemas, docs/scenario-schema.md, the README's options table
reference: $(STAMP)
	$(PY) -m scenarios.apps.reference --write

clean:
	rm -rf $(VENV) out .pytest_cache $(HOME)/.cache/foma/numba
