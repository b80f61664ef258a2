"""Recipes that re-create the figures of van Zon & MacKintosh, PRL 93, 038001 (2004).

One module per figure (:mod:`~granulargas.figures.fig1` ... :mod:`~granulargas.figures.fig5`),
each with its settings from the paper, the runs it needs, the plot and the numbers it checks;
:mod:`~granulargas.figures.common` the settings and the run cache (on the sweep's tasks, store
and back-ends),
:mod:`~granulargas.figures.reproduce` runs them all and writes the reproduction table.
"""

from granulargas.figures.common import Runner, Settings

__all__ = ["Runner", "Settings"]
