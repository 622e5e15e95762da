# Two commands do all the set-up on a fresh machine with Python 3 and make:
#   make reproduce   venv + install + every analysis figure and its data (analyses/out/)
#   make test        venv + install + the test suite
#   make docs        venv + install + the documentation site (docs/_build/html/index.html)
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
FIGURES := $(sort $(wildcard analyses/fig*.py))

.PHONY: install test reproduce benchmark lint docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

test: install
	$(BIN)/python -m pytest -n auto

reproduce: install
	@set -e; for f in $(FIGURES); do echo "== $$f"; MPLBACKEND=Agg $(BIN)/python $$f; done
	@echo "== report of the paper preset -> analyses/out/report/"
	mkdir -p analyses/out && MPLBACKEND=Agg $(BIN)/brakectl report --preset paper --out analyses/out/report

benchmark: install
	@set -e; for f in $(sort $(wildcard analyses/benchmark_*.py)); do echo "== $$f"; $(BIN)/python $$f; done

# the test extra holds the docs extra (the suite builds the site too). -W: a warning (a broken
# reference, a docstring docutils cannot read, a gallery script that fails) fails the build
docs: install
	$(BIN)/sphinx-build -W --keep-going -q -b html -d docs/_build/doctrees docs docs/_build/html
	@echo "open docs/_build/html/index.html"

lint: install
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) analyses/out docs/_build docs/api docs/gallery
