"""Running it all: the restartable stages of a reproduction and of the sweep, their run folders.

Owns: ``pipeline`` (``reproduce``, ``rewrite_report``), ``stages`` (the table of a reproduction's
stages, their keys and outputs), ``meaning_stage``, ``run_folder`` (stage markers, the guards against
replacing a run), ``sweep_runner`` (running the sweep's cells: tasks and workers), ``sweep_files``
(the sweep's stored files and their markers).

May import: every layer below (base, sim, learning, experiments, findings, reports).
"""
