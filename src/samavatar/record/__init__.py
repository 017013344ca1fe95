"""What records or shows a run, above the simulated world: the closed loop that flies and logs it
(``loop``, ``log``), the robot for Foxglove's 3D panel (``scene``), its rosbag2 flavour
(``rosbag``), the live Foxglove server (``live``), the eyes drawn in a process of their own
(``render_process``) and the task videos (``video``)."""
