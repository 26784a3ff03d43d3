"""icubwords: a reproduction of Marocco, Cangelosi, Fischer & Belpaeme (2010).

A simulated iCub (pybullet) learns what "action words" mean by pushing objects.
The pipeline, module by module:

world (``robot``, ``objects``, ``vision``, ``world``) -> recording (``recording``)
-> network/BPTT (``network``, ``bptt``, ``bptt_batched``, ``training``, ``training_files``)
-> experiments -> analysis -> plots; ``pipeline`` runs them as stages, ``results`` holds
what they found and ``report`` sets it next to the paper (README.md, "Architecture").
"""

__version__ = "0.3.0"
