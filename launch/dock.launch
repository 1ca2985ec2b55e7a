<?xml version="1.0"?>
<!-- Software in the loop (docs/model.md, docs/scenarios.md): the ODE simulator, the DS disturbance
     and the docking NMPC.
     roslaunch auv_docking dock.launch scenario:=vertical predict:=false real_time_factor:=0
     The run ends by itself after docking + settle time or at the timeout (the simulator is
     required="true"), having written result_file (JSON) and the CSV beside it. -->
<launch>
  <!-- static | vertical | lateral (config/scenarios/<scenario>.yaml), or scenario_file:= a path. -->
  <arg name="scenario" default="static"/>
  <arg name="scenario_file" default="$(find auv_docking)/config/scenarios/$(arg scenario).yaml"/>
  <!-- Overrides of the scenario's MPC switches; "" keeps the scenario's value. -->
  <arg name="predict" default=""/>
  <arg name="ds_fov" default=""/>
  <arg name="auv_fov" default=""/>
  <arg name="soft" default=""/>
  <!-- 1.0 = real time; 0 = lockstep (each period waits for the MPC's answer; fastest). -->
  <arg name="real_time_factor" default="1.0"/>
  <!-- Wall-clock budget per solve [ms] ("" keeps config/mpc.yaml's). In lockstep the simulator waits
       for the answer, so by default the solve is not cut short there: the run is then the same on
       a loaded or a fast machine, and each solve's wall time is still recorded against the period. -->
  <arg name="time_budget_ms" default="$(eval '0' if float(arg('real_time_factor')) == 0 else '')"/>
  <!-- Result JSON (and .csv beside it); "" writes nothing. -->
  <arg name="result_file" default=""/>
  <!-- Overrides of the scenario's run.timeout / run.settle_time [s of simulated time]; "" keeps them. -->
  <arg name="timeout" default=""/>
  <arg name="settle_time" default=""/>
  <!-- The simulator's command watchdog: zero thrust on every thruster while the newest thrust
       command is older than this [s of simulated time, at least one control period]; "" = 5
       control periods. -->
  <arg name="command_timeout" default=""/>
  <!-- false: the run goes on when mpc_node dies (the command watchdog then zeroes the thrust). -->
  <arg name="mpc_required" default="true"/>
  <!-- Where the MPC's DS state comes from (docs/camera.md#ros): truth = the simulator's DS odometry;
       camera = the simulator renders the AUV camera's image of the DS's AprilTags, tag_detector
       finds them and solves the DS pose, ds_estimator filters it with the AUV's odometry, and the
       MPC flies on that estimate (holding station while it is stale). -->
  <arg name="localization" default="truth"/>
  <arg name="camera_config" default="$(find auv_docking)/config/camera.yaml"/>
  <!-- Seed of the rendered images' sensor noise. -->
  <arg name="camera_seed" default="1"/>
  <arg name="rviz" default="false"/>
  <arg name="mpc_config" default="$(find auv_docking)/config/mpc.yaml"/>
  <arg name="vehicle_config" default="$(find auv_docking)/config/bluerov2_heavy.yaml"/>
  <arg name="output" default="screen"/>

  <!-- Every node runs on the simulator's /clock. -->
  <param name="use_sim_time" value="true"/>

  <node pkg="auv_docking" type="simulator_node" name="simulator" output="$(arg output)" required="true">
    <param name="scenario_file" value="$(arg scenario_file)"/>
    <param name="mpc_config" value="$(arg mpc_config)"/>
    <param name="vehicle_config" value="$(arg vehicle_config)"/>
    <param name="predict" value="$(arg predict)"/>
    <param name="ds_fov" value="$(arg ds_fov)"/>
    <param name="auv_fov" value="$(arg auv_fov)"/>
    <param name="soft" value="$(arg soft)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="result_file" value="$(arg result_file)"/>
    <param name="timeout" value="$(arg timeout)"/>
    <param name="settle_time" value="$(arg settle_time)"/>
    <param name="command_timeout" value="$(arg command_timeout)"/>
    <param name="camera" value="$(eval arg('localization') == 'camera')"/>
    <param name="camera_config" value="$(arg camera_config)"/>
    <param name="camera_seed" value="$(arg camera_seed)"/>
  </node>

  <group if="$(eval arg('localization') == 'camera')">
    <node pkg="auv_docking" type="tag_detector_node" name="tag_detector" output="$(arg output)" required="true">
      <param name="camera_config" value="$(arg camera_config)"/>
    </node>
    <node pkg="auv_docking" type="ds_estimator_node" name="ds_estimator" output="$(arg output)" required="true">
      <param name="camera_config" value="$(arg camera_config)"/>
      <param name="vehicle_config" value="$(arg vehicle_config)"/>
    </node>
  </group>

  <node pkg="auv_docking" type="disturbance_node" name="disturbance" output="$(arg output)" required="true">
    <param name="scenario_file" value="$(arg scenario_file)"/>
  </node>

  <node pkg="auv_docking" type="mpc_node" name="mpc" output="$(arg output)" required="$(arg mpc_required)">
    <param name="scenario_file" value="$(arg scenario_file)"/>
    <param name="mpc_config" value="$(arg mpc_config)"/>
    <param name="vehicle_config" value="$(arg vehicle_config)"/>
    <param name="predict" value="$(arg predict)"/>
    <param name="ds_fov" value="$(arg ds_fov)"/>
    <param name="auv_fov" value="$(arg auv_fov)"/>
    <param name="soft" value="$(arg soft)"/>
    <param name="time_budget_ms" value="$(arg time_budget_ms)"/>
    <param name="localization" value="$(arg localization)"/>
    <param name="camera_config" value="$(arg camera_config)"/>
    <remap if="$(eval arg('localization') == 'camera')" from="ds/odom" to="ds/odom_estimate"/>
  </node>

  <!-- RViz is optional: rviz/docking.rviz and the rviz binary may be absent; neither is required. -->
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" required="false"
        args="-d $(find auv_docking)/rviz/$(eval 'camera' if arg('localization') == 'camera' else 'docking').rviz"/>
</launch>
