"""The simulated world and what it records: the iCub at the desk, its eye, the scripted reach.

Owns: ``robot`` (the official iCub URDF, reduced), ``objects`` (the training objects and probes),
``vision`` (the left-eye camera, silhouette, roundness, fixation modes), ``silhouette`` (the analytic
eye), ``camera`` (the world's eye: pose, image, fixation servo), ``settings`` (``WorldSettings``),
``world`` (``World``: one pybullet trial, and its ``SensorSample``), ``units`` (the sensorimotor vector:
which unit is which sensor or word), ``recording`` (the scripted reach, ``Trial``, the training set).

May import: :mod:`icubwords_lib.base`.
"""
