"""What is shown: the figures, the text tables and ``REPRODUCTION.md``; they render, they do not judge.

Owns: ``report`` (``REPRODUCTION.md``), ``plots_world``, ``plots_training``, ``plots_network``,
``plots_experiments``, ``plots_cue_conflict``, ``plots_sweep`` (the paper's figures and beyond),
``figure_backend`` (figures drawn to files unless a notebook shows them).

May import: every layer below (:mod:`~icubwords_lib.base`, :mod:`~icubwords_lib.sim`,
:mod:`~icubwords_lib.learning`, :mod:`~icubwords_lib.experiments`, :mod:`~icubwords_lib.findings`).
"""
