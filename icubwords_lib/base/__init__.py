"""Infrastructure every layer uses: nothing here knows the experiment.

Owns: ``errors`` (``InputError``), ``checks`` (bounds and value checks), ``fileio`` (atomic writes,
checked reads of JSON, arrays and notebooks), ``settings_json`` (reading stored settings),
``intervals`` (95 % intervals over controllers), ``stage_cache`` (the one key function and marker
scheme of restartable stages), ``workers`` (worker processes or a Dask cluster), ``checkout`` (where
the checkout's folders are), ``progress``, ``quiet`` (silencing pybullet's C-level output),
``tables`` (text tables).

May import: the standard library and third-party packages only, and ``icubwords_lib`` itself (the
version); no other layer.
"""
