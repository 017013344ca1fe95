"""The simulated world, and the only package that knows MuJoCo: the MJCF generated from the
parameters (``mjcf``, ``world``), the DJI autopilot stand-in, the sensors, the world's imperfections
and faults, and the simulator (``simulator`` on ``sensing`` and ``core``) with its inner loops in C
(``native``, ``inner.c``). What records or shows a run is :mod:`samavatar.record`, above it."""
