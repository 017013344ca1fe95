"""samavatar: the Suspended Aerial Manipulation Avatar (SAM-A) as software.

The numpy model of the robot lives in :mod:`samavatar.params`, :mod:`samavatar.kinematics`,
:mod:`samavatar.tendons`, :mod:`samavatar.mass`, :mod:`samavatar.dynamics` and
:mod:`samavatar.compensation`.
"""

__version__ = "0.1.0"
