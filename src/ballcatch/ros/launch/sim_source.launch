<!-- The simulated world: ball_source (throws, noisy ball points or synthetic Kinect frames, and
     the simulated /clock with the frame barrier) and, for camera frames, the vision node.
     Sets /use_sim_time: every node of the graph then runs on the simulated clock. -->
<launch>
  <arg name="source" default="points"/>
  <arg name="rate" default="30"/>
  <arg name="detector" default="fused"/>
  <arg name="clock" default="true"/>
  <arg name="lockstep" default="true"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="grid" default="0.005"/>
  <arg name="state_lag" default="0.006"/>
  <arg name="capture_radius" default="0.01"/>
  <arg name="camera_scale" default="1.0"/>

  <param name="/use_sim_time" value="$(arg clock)" type="bool"/>

  <node pkg="ballcatch" type="node" name="ball_source" args="ball_source" output="log">
    <param name="mode" value="$(arg source)"/>
    <param name="rate" value="$(arg rate)" type="double"/>
    <param name="clock" value="$(arg clock)" type="bool"/>
    <param name="lockstep" value="$(arg lockstep)" type="bool"/>
    <param name="real_time_factor" value="$(arg real_time_factor)" type="double"/>
    <param name="grid" value="$(arg grid)" type="double"/>
    <param name="state_lag" value="$(arg state_lag)" type="double"/>
    <param name="capture_radius" value="$(arg capture_radius)" type="double"/>
    <param name="camera_scale" value="$(arg camera_scale)" type="double"/>
  </node>

  <node if="$(eval source == 'camera')" pkg="ballcatch" type="node" name="vision" args="vision"
        output="log">
    <param name="detector" value="$(arg detector)"/>
  </node>
</launch>
