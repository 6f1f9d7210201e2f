"""Adapters: the only code that knows MuJoCo indices and frames (one module per plant)."""
