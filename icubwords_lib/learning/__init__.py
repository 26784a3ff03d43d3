"""The learning: the recurrent network and back-propagation through time, by hand in NumPy.

Owns: ``network`` (the 8-H-8 network of logistic units, Eqs. 1-2), ``bptt`` (the closed-loop
forward pass, the readable reference BPTT, Eqs. 3-4, the gradient check), ``bptt_batched`` (the same
for R replications at once), ``stop_rules``, ``recipe`` (``TrainingSettings``, the named recipes),
``training`` (``train_replications``), ``files`` (``controllers.npz``, ``training_set.npz``).

May import: :mod:`icubwords_lib.base`, :mod:`icubwords_lib.sim`.
"""
