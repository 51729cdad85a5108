"""Input/output: bags (ROS 1 and ROS 2, read and written without a ROS install) and data on disk."""
