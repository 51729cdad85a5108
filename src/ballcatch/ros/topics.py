"""Topic, frame and parameter names of the ballcatch ROS graph (SPEC §11). Pure constants."""

#: Ball point measured by the vision node (geometry_msgs/PointStamped, world frame, m).
BALL_POINT = "/ballCord"
#: Ball marker for RViz (visualization_msgs/Marker, a sphere).
BALL_MARKER = "/ball3D"
#: Catch point chosen by the strategy (geometry_msgs/PoseStamped, world frame).
CATCH_POINT = "/catch_point"
#: Predicted trajectory (visualization_msgs/MarkerArray: small spheres; the catch point in green).
PREDICTED_TRAJECTORY = "/predicted_trajectory"
#: Arm state (sensor_msgs/JointState, the 7 Cyton joints).
JOINT_STATES = "/joint_states"
#: Joint velocity command of the IK node (sensor_msgs/JointState: names + velocity, rad/s).
JOINT_VELOCITY_COMMAND = "/joint_velocity_command"

#: Fixed frame of the graph: the world = robot base frame (SPEC §2).
WORLD_FRAME = "world"
BASE_FRAME = "base_link"
END_EFFECTOR_FRAME = "end_effector"

#: Parameter holding the URDF text (read by robot_state_publisher and RViz).
ROBOT_DESCRIPTION = "/robot_description"
