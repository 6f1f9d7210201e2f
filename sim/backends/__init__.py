"""Backends: the analytic reduced model and the MuJoCo twin, selected by a string key."""
