<library path="lib/libauv_docking_rviz_plugin">
  <class name="auv_docking/Docking" type="auv_docking::rviz_plugin::DockingDisplay"
         base_class_type="rviz::Display">
    <description>
      Docking run of auv_docking (thesis Figs. 6.1, 6.2): the AUV and DS camera FOV pyramids
      (auv_docking/FovPyramids) with optional plane normals, the predicted AUV, docked-pose and DS
      paths (nav_msgs/Path), the vehicles and connectors from TF, coloured red when a co-visibility
      constraint is violated and green once docked (auv_docking/DockingStatus).
    </description>
    <message_type>auv_docking/FovPyramids</message_type>
  </class>
</library>
