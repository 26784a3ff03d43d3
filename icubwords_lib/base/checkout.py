"""Where the folders of this checkout are, named in one place.

``LIBRARY``: the ``icubwords_lib`` package folder; ``CHECKOUT``: the folder holding it (a clone of
the project: ``notebooks/``, ``figures/``, ``teacher/``, ... beside the package when installed in
editable mode, as ``environment.txt`` does); ``FIGURES``: the committed results.
"""

from __future__ import annotations

from pathlib import Path

#: the library's package folder (``icubwords_lib/``)
LIBRARY: Path = Path(__file__).resolve().parents[1]
#: the project's checkout: the folder that holds the package
CHECKOUT: Path = LIBRARY.parent
#: the committed results (``figures/``)
FIGURES: Path = CHECKOUT / "figures"
