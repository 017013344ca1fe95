"""The operator station and its link: one versioned protocol (``protocol``), the operator's mapping
(``mapping``), the robot side (``side``), the server and its session (``server``, ``session``), the
scripted and local operators, replay, and the page in ``web/``."""
