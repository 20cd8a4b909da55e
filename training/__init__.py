"""Training, evaluation, benchmarks, reports and the ``ri-gym`` command line."""
