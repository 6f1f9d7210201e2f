"""The report's figures: our version of the dissertation's figures (:mod:`.figures`) and the
reduced-vs-MuJoCo overlays of every twin (:mod:`.overlay`), in one look (:mod:`.style`).

Import the submodules directly (``from sim.report.figures import FIGURES, render_all``);
this package imports nothing itself, so that ``import sim.report`` stays cheap.
"""
