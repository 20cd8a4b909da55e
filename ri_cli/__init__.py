"""The ``ri-gym`` command line: one thin layer over the library, the planner and training."""
