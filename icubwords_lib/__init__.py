"""icubwords: a reproduction of Marocco, Cangelosi, Fischer & Belpaeme (2010).

A simulated iCub (pybullet) learns what "action words" mean by pushing objects.
The pipeline, layer by layer (each a package; README.md, "Architecture"):

``base`` -> ``sim`` (the world, the recording) -> ``learning`` (the network, BPTT, training)
-> ``experiments`` (the open loop, the battery, the probes, the results) -> ``findings`` (the
paper's findings judged) -> ``reports`` (figures, ``REPRODUCTION.md``) -> ``runs`` (``reproduce``,
the sweep) -> ``course`` -> ``cli``.
"""

__version__ = "0.3.0"
