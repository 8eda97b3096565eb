# nlgpc — replication of Katende & Jutan (1996). `make help` lists the targets.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
LOCK   := requirements.lock
# `make lock` refreshes the lock to the newest versions that pyproject.toml allows;
# `make lock LOCK_ARGS=` keeps the current pins and only adds what a change needs.
LOCK_ARGS ?= --upgrade
PIP_TOOLS := pip-tools==7.7.0
# uv installs the lock in seconds, hashes checked as with pip: the uv on the PATH, else one
# pip installs into .venv-uv first (pinned; if that fails, pip installs the lock);
# `make venv UV=` forces pip. Measured times are in README.md.
UV_VERSION := 0.13.15
ifeq ($(origin UV),undefined)
UV := $(or $(shell command -v uv 2>/dev/null),$(abspath $(VENV)-uv)/bin/uv)
endif

.DEFAULT_GOAL := help
# Python's bytecode cache is written (__pycache__, ignored by git, removed by `make clean`)
# even where PYTHONDONTWRITEBYTECODE is set, as in many container images: without it each
# of make test's processes compiles the project again and pytest rewrites every test
# module again (collection 17 s of CPU a worker instead of 7 s, measured).
unexport PYTHONDONTWRITEBYTECODE
.PHONY: help venv lock figures results report test quick regression lint format bench clean mutation studies multiverse package-test slurm-test

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-13s %s\n", $$1, $$2}'

# Every package at the exact version and hash of requirements.lock, then nlgpc itself
# (editable, no dependency resolution, built with the locked setuptools).
$(STAMP): pyproject.toml setup.py $(LOCK)
	@$(PYTHON) -c 'import sys; v = sys.version_info; sys.exit(0 if (3, 11) <= v[:2] < (3, 14) else "nlgpc needs Python 3.11-3.13, found %d.%d" % v[:2])'
	$(PYTHON) -m venv $(VENV)
	@if [ "$(UV)" = "$(abspath $(VENV)-uv)/bin/uv" ] && [ ! -x "$(UV)" ]; then \
	    echo "installing uv $(UV_VERSION) into $(VENV)-uv (it installs the lock in seconds)"; \
	    ( $(PYTHON) -m venv $(VENV)-uv && $(VENV)-uv/bin/python -m pip install --quiet uv==$(UV_VERSION) ) \
	    || echo "uv not installed: pip installs the lock (about 2 minutes)"; fi
	@if [ -n "$(UV)" ] && [ -x "$(UV)" ]; then \
	    set -x; \
	    $(UV) pip install --quiet --python $(PY) --compile-bytecode --require-hashes --no-deps -r $(LOCK) && \
	    $(UV) pip install --quiet --python $(PY) --no-deps --no-build-isolation -e .; \
	else \
	    set -x; \
	    $(PY) -m pip install --quiet --require-hashes --no-deps -r $(LOCK) && \
	    $(PY) -m pip install --quiet --no-deps --no-build-isolation -e .; \
	fi
	$(PY) -m pip check
	@touch $(STAMP)

venv: $(STAMP) ## create .venv with the exact versions of requirements.lock, nlgpc editable

lock: ## refresh requirements.lock on purpose (pip-compile of pyproject.toml, with hashes)
	$(PYTHON) -m venv $(VENV)-lock
	$(VENV)-lock/bin/python -m pip install --quiet $(PIP_TOOLS)
	$(VENV)-lock/bin/python -m piptools compile --quiet $(LOCK_ARGS) --extra test \
	    --all-build-deps --generate-hashes --allow-unsafe --strip-extras \
	    --no-emit-index-url --no-emit-find-links --output-file $(LOCK) pyproject.toml
	@echo "$(LOCK) refreshed: review \`git diff $(LOCK)\`, run \`make results\`, commit both"

# The claims' -map rows read the tuning map's best GPC tuning: the map (a study) is made
# before the claims. Committed, so a clone only re-runs it when the file is missing.
MAP_BEST := results/gpc_best_vs_nlgpc.csv
$(MAP_BEST): | $(STAMP)
	$(PY) -m experiments.studies.tuning_map

# make figures keeps each run in $(CACHE) and gives it again while the code, the configs and
# the libraries are unchanged (experiments/app/cache.py); `make figures CACHE=` runs all afresh.
# make results and make test never read it.
CACHE ?= .cache/runs
figures: $(STAMP) $(MAP_BEST) ## run every paper experiment and the claims: figures/, results/, REPORT.md
	$(PY) -m experiments.paper.reproduce $(if $(CACHE),--cache $(CACHE))
	$(PY) -m experiments.report

results: $(STAMP) $(MAP_BEST) ## regenerate the committed reference results/ (no figures), on purpose
	$(PY) -m experiments.paper.reproduce --no-figures

report: $(STAMP) ## regenerate results/ledger.csv, figures/claims/ (one per claims row) and REPORT.md from results/
	$(PY) -m experiments.studies.ledger_csv
	$(PY) -m experiments.studies.claim_figures
	$(PY) -m experiments.report

# pytest-xdist: one worker per core, the tests of one xdist_group on one worker (a wheel
# built once); `make test PYTEST_ARGS=` runs in one process
PYTEST_ARGS ?= -n auto --dist loadgroup
# e.g. REGRESSION_ARGS="--times t.json": the regression's wall and CPU seconds per part (make bench)
REGRESSION_ARGS ?=
test: $(STAMP) ## unit tests, then every committed result re-run and compared with results/
	$(PY) -m pytest $(PYTEST_ARGS)
	$(PY) -m experiments.checks.regression $(if $(FULL),--full) $(REGRESSION_ARGS)

quick: $(STAMP) ## for development: the unit tests not marked slow, no regression (not the whole check)
	$(PY) -m pytest $(PYTEST_ARGS) -m "not slow"

# OTHER_CPU=1: the regression as on another x86-64 CPU (OpenBLAS's Nehalem kernels, numpy
# without its AVX2 loops), whose last bits differ: what docs/data.md says holds across machines
OTHER_CPU_ENV := NPY_DISABLE_CPU_FEATURES=X86_V3 OPENBLAS_CORETYPE=Nehalem
regression: $(STAMP) ## only the comparisons with results/ (FULL=1: the whole multiverse too; OTHER_CPU=1: as on another CPU)
	$(if $(OTHER_CPU),$(OTHER_CPU_ENV)) $(PY) -m experiments.checks.regression $(if $(FULL),--full)

package-test: $(STAMP) ## build the wheel, install it in a temporary venv, run it from another folder
	PYTHON=$(PYTHON) LOCK=$(CURDIR)/$(LOCK) UV=$(UV) .ci/package_test.sh

slurm-test: $(STAMP) ## the README's cluster sweep on a real one-node Slurm cluster (root: CI)
	PY=$(CURDIR)/$(PY) .ci/slurm_test.sh

lint: $(STAMP) ## ruff check and format check
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP) ## ruff format and autofix
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

mutation: $(STAMP) ## mutation score of the claims' decision modules (mutmut, ~10 min; not in test)
	$(PY) -c "import shutil; shutil.rmtree('mutants', ignore_errors=True)"
	mkdir -p .cache
	$(PY) -m mutmut run >.cache/mutmut.log 2>&1 || true
	$(PY) -m mutmut export-cicd-stats >/dev/null
	$(PY) -m mutmut results
	$(PY) -c 'import json, sys; s = json.load(open("mutants/mutmut-cicd-stats.json")); k, t = s["killed"], s["total"]; n = t - sum(v for x, v in s.items() if x != "total"); n and sys.exit(f"error: mutmut left {n} of {t} mutants unchecked (did its clean test run fail?); see .cache/mutmut.log"); print(f"mutation score: {k}/{t} killed = {100 * k / t:.1f} % (needs >= 90 %)"); sys.exit(k < 0.9 * t)'

studies: $(STAMP) ## beyond the paper: GPC tuning map, yardsticks (nmpc, the limit, its lower bounds), disturbances, causes
	$(PY) -m experiments.studies.tuning_map
	$(PY) -m experiments.studies.yardsticks
	$(PY) -m experiments.studies.limit_bounds
	$(PY) -m experiments.studies.disturbances
	$(PY) -m experiments.studies.causes

multiverse: $(STAMP) ## every claims row under each reading (the claims' seeds; SEEDS=N; READINGS=joint splices only those in; resumes from the run cache)
	$(PY) -m experiments.studies.multiverse $(if $(SEEDS),--seeds $(SEEDS)) $(if $(CACHE),--cache $(CACHE)) $(if $(READINGS),--readings '$(READINGS)')
	$(PY) -m experiments.claims.assemble
	$(PY) -m experiments.studies.claim_figures

bench: $(STAMP) ## time per closed-loop sample (NLGPC, GPC) and the paper runs; then the users' commands
	$(PY) -m experiments.checks.bench
	$(PY) -m experiments.checks.bench --commands $(if $(WITH_TEST),--with-test)
	$(PY) -m experiments.checks.bench_yardsticks

clean: ## remove the venv, caches (the run cache too) and Hydra outputs (not results/ or figures/)
	rm -rf $(VENV) $(VENV)-lock $(VENV)-uv .cache .pytest_cache .ruff_cache .hypothesis outputs multirun *.egg-info
	find nlgpc experiments tests examples hydra_plugins -name __pycache__ -type d -prune -exec rm -rf {} +
