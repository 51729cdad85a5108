"""ROS 1 adapters: URDF, RViz config, process helpers, nodes.

Only modules here import rospy, and only those that need it: ``robot_description``
and ``topics`` are pure Python; ``processes`` uses no rospy either.
"""
