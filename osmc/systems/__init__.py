"""Reduced models of the dissertation, one module per plant (stem used verbatim everywhere)."""
