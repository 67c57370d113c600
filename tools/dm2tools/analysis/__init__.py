"""The analyses of the paper's Section IV, each a
:class:`~.base.Dm2Analysis` (the protocol of MDAnalysis's ``AnalysisBase``, :mod:`.base`).

:mod:`.front` (R2), :mod:`.stress` (R1), :mod:`.freesurface` (R5-R8), :mod:`.vortices`
(R3-R4), :mod:`.distributions` (R10), :mod:`.ejecta` (R11-R12).
"""
