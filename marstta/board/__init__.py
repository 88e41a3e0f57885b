"""The results board: ``marstta board RESULTS_DIR ... --out SITE/`` writes a static site
(leaderboard, failures, one page per episode and per task) that opens from disk.

:mod:`.records` reads the records and counts them with :mod:`marstta.bench.stats`,
:mod:`.maps` regenerates each task's map and draws it, :mod:`.site` writes the pages;
the viewer is ``static/board.js`` (vanilla JavaScript over SVG, no library).
"""

from .site import build_board

__all__ = ["build_board"]
