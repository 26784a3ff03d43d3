"""The experiments: the trained controllers driving the robot in open loop, and what they do.

Owns: ``protocol`` (``PaperReading``: each open point of the paper's method as a setting, the
readings), ``reproduce_settings`` (``ReproduceSettings``: a reproduction's settings, holding its
reading), ``open_loop`` (one open-loop run, its ``RunRecord``, the one worker entry point),
``battery`` (the four conditions of Figure 6), ``early_runs`` (battery trials started while training
goes on), ``analysis`` (the probes, Figures 7 and 8, the meaning map), ``cue_conflict`` (the look
against the behaviour), ``results`` and ``run_intervals`` (the typed results of a run, with their
intervals over controllers).

May import: :mod:`icubwords_lib.base`, :mod:`icubwords_lib.sim`, :mod:`icubwords_lib.learning`.
"""
