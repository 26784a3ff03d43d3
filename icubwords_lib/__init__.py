"""icubwords: a reproduction of Marocco, Cangelosi, Fischer & Belpaeme (2010).

A simulated iCub (pybullet) learns what "action words" mean by pushing objects.
The pipeline, module by module:

world (``robot``, ``objects``, ``vision``, ``world``) -> recording (``recording``)
-> network/BPTT (``network``, ``bptt``, ``training``) -> experiments
-> analysis -> plots.
"""

__version__ = "0.2.0"
