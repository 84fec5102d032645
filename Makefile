# bie_mpi developer targets.  Everything goes through the repo-local .venv made by scripts/setup.sh.
SHELL := /bin/bash
.DEFAULT_GOAL := test

VENV_PY := .venv/bin/python
# The wrapper written by setup.sh (lets OpenMPI run as root); plain mpirun if it is missing.
MPIRUN ?= $(if $(wildcard .venv/bin/mpirun),.venv/bin/mpirun,mpirun)
NP ?= 2
CASE ?= cases/penny.yaml
PYTEST_ARGS ?= -q tests

.PHONY: setup run test

setup:
	bash scripts/setup.sh

run: setup
	$(MPIRUN) -n $(NP) $(VENV_PY) -m bie_mpi $(CASE) --overwrite

# pytest exits 5 when it collects no test: that is a failure here.
test: setup
	@set +e; $(VENV_PY) -m pytest $(PYTEST_ARGS); rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests -- treated as a failure" >&2; exit 1; fi; \
	exit $$rc
