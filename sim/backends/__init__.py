"""Backends: the analytic reduced model and the MuJoCo twin, each a module with ``run`` and
``run_chunks``, named by key in :func:`sim.runner.backend_module`."""
