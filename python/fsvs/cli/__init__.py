"""The ``fsvs`` command line (the console script ``fsvs = "fsvs.cli:main"``).

:mod:`fsvs.cli.main` has the parser and the simulation commands (``run``,
``demo``, ``reproduce``, ``campaign``, ``list``, ``show``), :mod:`fsvs.cli.image`
the image commands (``velocity``, ``track``, ``render``).
"""

from .main import CORRESPONDENCE_FREE_RUNS, DEMO_SCENARIO, main, summary_lines

__all__ = ["CORRESPONDENCE_FREE_RUNS", "DEMO_SCENARIO", "main", "summary_lines"]
