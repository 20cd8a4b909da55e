# make test | make test-all | make test-release | make lint | make bench  (OMP_NUM_THREADS=1: more threads make SB3 slower on small machines)
export OMP_NUM_THREADS := 1
export MPLBACKEND := Agg
PY ?= python

.PHONY: test test-all test-release lint bench reproduce
# the default tier (about 2 minutes on 2 cores); test-all is the README's and CI's command
test:
	$(PY) -m pytest -q -n auto

test-all:
	$(PY) -m pytest -q -n auto && $(PY) -m pytest -q -n auto -m "slow or rollout"

# before each release: a zoo card retrained from scratch must reproduce its numbers
test-release:
	$(PY) -m pytest -q -m release

lint:
	ruff check .
	mypy

bench:
	$(PY) benchmarks/bench_information.py
	$(PY) benchmarks/bench_env.py
	$(PY) benchmarks/bench_planner.py

reproduce:
	ri-gym reproduce --out results/reproduction
