"""The onboard software: numpy only. It takes a RobotState and returns a Command; it knows
nothing of MuJoCo, the network or files."""
