"""dm2tools: the analysis of DM2 shock-impact runs (Yano & Horie, PRB 59, 13672 (1999)).

Readers of a run directory (:mod:`dm2tools.rundir`), the analyses of the paper's Section IV
(:mod:`dm2tools.analysis`, declared in :mod:`dm2tools.catalog`), figures (:mod:`dm2tools.figures`),
the validation report (:mod:`dm2tools.report`), the campaign (:mod:`dm2tools.campaign`) and the
``dm2`` command (:mod:`dm2tools.cli`).
"""

__version__ = "0.1.0"
