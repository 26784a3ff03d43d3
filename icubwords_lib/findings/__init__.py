"""The findings: the paper's results held against a run, with intervals over controllers.

Owns: ``judge`` (the one judge: one function per finding of the paper over a run record, the table
of the paper's values, the verdicts of ``REPRODUCTION.md``), ``scores`` (the findings counted over
a reading's runs, their distance from the paper), ``sweep`` (the sweep's settings, cells, the rule
that picks the default reading, its report), ``compare`` (a run against the committed run of its
reading).

May import: :mod:`icubwords_lib.base`, :mod:`icubwords_lib.sim`, :mod:`icubwords_lib.learning`,
:mod:`icubwords_lib.experiments`.
"""
