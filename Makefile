# The two commands of the README: `make book` and `make test`.
SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
PY ?= python3.11
VENV := .venv
# The banner on every page of a quick build: its numbers come from shrunken experiments.
QUICK_BANNER := Quick build (HCS_QUICK=1): every experiment is shrunk, so no number on this page is a result of the book and no claim of the thesis is judged. Run make book for the full-size build.
STAMP := $(VENV)/.installed
# pip installs without byte-compiling its ~14,000 modules (half of the install's time); Python compiles the
# ~3,000 that the book imports when it first imports them, so the recipes must be allowed to write them
unexport PYTHONDONTWRITEBYTECODE

.PHONY: book test env bench clean drive chapter timings compare rekeyed robustness

$(STAMP): environment.txt pyproject.toml
	test -x $(VENV)/bin/python || $(PY) -m venv $(VENV)
	$(VENV)/bin/pip install -q --no-compile pip==26.3 setuptools==84.2.1
	$(VENV)/bin/pip install -q --no-compile -r environment.txt
	$(VENV)/bin/pip install -q --no-compile --no-deps --no-build-isolation -e .
	touch $(STAMP)

env: $(STAMP)

# Whole book, every chapter executed at full size, strictly.
book: $(STAMP)
	rm -rf _build/.jupyter_cache
	mkdir -p _build
	HCS_QUICK=0 HCS_PROGRESS=0 $(VENV)/bin/jupyter-book build . -W -n --keep-going --all 2>&1 | tee _build/book.log

# All tests: lint (ruff), library unit/property tests and nbval over every chapter (quick mode) on
# TEST_WORKERS processes (pytest-xdist: each test file on one worker; the chapters first, spread over the workers,
# Chapters 4, 5, 8 in order on one, Chapter 9 once every other chapter has run, then the slowest test files: conftest.py),
# then the strict quick-mode book build made from the chapters nbval executed (each chapter runs once).
TEST_WORKERS ?= 2
test: $(STAMP)
	$(VENV)/bin/ruff check hcs_lib tests benchmarks scripts conftest.py _ext
	rm -rf _build/quick
	mkdir -p _build
	HCS_QUICK=1 HCS_PROGRESS=0 HCS_STRICT_JIT=1 HCS_EXECUTED_DIR=_build/quick/executed $(VENV)/bin/python -m pytest -q \
		-n $(TEST_WORKERS) --dist loadfile --nbval-lax --nbval-current-env --nbval-cell-timeout=1200 chapters tests
	HCS_PROGRESS=0 $(VENV)/bin/python scripts/build_quick.py _build/quick/executed _build/quick \
		--banner "$(QUICK_BANNER)" --log _build/quick-book.log
	$(VENV)/bin/python scripts/check_html.py _build/quick/_build/html --banner "$(QUICK_BANNER)"

# Every benchmark: each prints ratios against a baseline run in the same process.
bench: $(STAMP)
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(VENV)/bin/python $$b; done

# One chapter executed, every page built (citations and links work): make chapter CH=ch08_human_to_model [QUICK=1]
CH ?= ch01_introduction
QUICK ?= 0
# QUICK takes 1/0, true/false, yes/no or on/off; anything else is refused (it would build at full size)
_YES := 1 true yes on TRUE YES ON True Yes On
_NO := 0 false no off FALSE NO OFF False No Off
QUICK_FLAG = $(if $(filter $(_YES),$(QUICK)),--quick,$(if $(filter-out $(_NO),$(QUICK)),BAD,))
chapter: $(STAMP)
	@test "$(QUICK_FLAG)" != BAD || { echo "QUICK must be 1 or 0 (or true/false, yes/no, on/off), got '$(QUICK)'"; exit 2; }
	HCS_PROGRESS=0 $(VENV)/bin/python scripts/build_chapter.py $(CH) $(QUICK_FLAG)

# Drive the simulator yourself and record the run: make drive ROAD=1 NAME=me (writes runs/NAME-roadROAD.npz).
ROAD ?= 1
NAME ?= reader
drive: $(STAMP)
	mkdir -p runs
	$(VENV)/bin/hcs-drive --road $(ROAD) --name $(NAME) --out runs/$(NAME)-road$(ROAD).npz

# Store the page times of the last build in book/timings.json and the README's table:
# make timings KIND=cold|warm (after make book) or KIND=quick LOG=_build/quick-book.log (after make test);
# PAGES="ch05_discontinuous_hcs ..." replaces only those pages (the ones a partly cached build recomputed).
KIND ?= warm
LOG ?= _build/book.log
timings: $(STAMP)
	$(VENV)/bin/python scripts/record_timings.py $(LOG) --kind $(KIND) $(if $(TOTAL),--total $(TOTAL),) \
		$(if $(PAGES),--merge --pages $(PAGES),)

# Two builds against the book's rule for a change that alters rounding: every verdict's outcome
# unchanged, every glued number inside its own spread (exit 1 otherwise): make compare A=DIR B=DIR
# (each a repository after make book); STRICT=1: every cached array and glued value identical.
compare: $(STAMP)
	@test -n "$(A)" -a -n "$(B)" || { echo "usage: make compare A=BEFORE_REPO B=AFTER_REPO [STRICT=1]"; exit 2; }
	$(VENV)/bin/python scripts/compare_builds.py $(A) $(B) $(if $(filter 1,$(STRICT)),--strict,)

# How fragile is the book? The whole book again with every subject run and learned model perturbed by
# (1 + 1e-12 N(0, 1)) (HCS_PERTURB; its results cached beside the others under their own keys), into
# _build/perturbed; then the spread rule between the two builds. Run after make book, then make book
# again (warm), so that Chapter 9's robustness section and the scoreboard read both.
robustness: $(STAMP)
	mkdir -p _build
	HCS_QUICK=0 HCS_PROGRESS=0 HCS_PERTURB=1e-12 $(VENV)/bin/jupyter-book build . -W -n --keep-going --all \
		--path-output _build/perturbed 2>&1 | tee _build/perturbed.log
	$(VENV)/bin/python scripts/compare_builds.py . _build/perturbed --records-after full-perturbed-1e-12 \
		--cache-after .hcs_cache | tee _build/robustness.txt || true

# Which pages' cached results the working tree would recompute, and about how long that takes
# (from book/timings.json): the price of a change before making it.
rekeyed: $(STAMP)
	$(VENV)/bin/python scripts/rekeyed.py

clean:
	rm -rf _build .hcs_cache
