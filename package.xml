<?xml version="1.0"?>
<package format="3">
  <name>phantom_premium_1_5_description</name>
  <version>0.1.0</version>
  <description>URDF of the PHANToM Premium 1.5 haptic master arm, generated from the paper's D-H table
    with Table 2's dynamic parameters and an exact parallelogram (mimic joints).</description>
  <maintainer email="maintainers@invalid.example">phantom-premium developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>urdf</exec_depend>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
