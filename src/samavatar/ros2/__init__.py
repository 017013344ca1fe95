"""ROS 2 without a ROS install: the wire conventions of rmw_zenoh (:mod:`.rmw_zenoh`) over
eclipse-zenoh, with CDR and type hashes from rosbags. Optional: ``pip install samavatar[ros2]``."""
