"""The five post-disaster tasks of the paper as simulated scenarios: their scenes, the referee that
judges them (``monitor``), the scripted operators (``scripts``) and the runner that flies them."""
