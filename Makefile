# make test | make lint | make bench  (OMP_NUM_THREADS=1: more threads make SB3 slower on small machines)
export OMP_NUM_THREADS := 1
export MPLBACKEND := Agg
PY ?= python

.PHONY: test lint bench reproduce
test:
	$(PY) -m pytest -q -m "not expensive"

lint:
	ruff check .
	mypy

bench:
	$(PY) benchmarks/bench_information.py
	$(PY) benchmarks/bench_env.py
	$(PY) benchmarks/bench_planner.py

reproduce:
	ri-gym reproduce --out results/reproduction
