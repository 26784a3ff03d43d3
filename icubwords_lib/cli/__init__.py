"""The command line (``python -m icubwords_lib``): one module per group of commands.

Owns: ``commands`` (the parser, ``main``), ``args`` (argument types), ``world``, ``train``,
``experiments``, ``reproduce``, ``sweep``, ``grade``, ``release``.

May import: every layer. No other layer imports it.
"""
