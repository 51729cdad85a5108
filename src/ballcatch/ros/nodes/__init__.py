"""ROS 1 nodes, each a module run as ``python -m ballcatch.ros.nodes.<name>`` (sys.executable)."""
