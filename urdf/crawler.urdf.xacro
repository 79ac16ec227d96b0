<?xml version="1.0"?>
<!--
  The crawler's body for robot_state_publisher: N segments as prismatic joints along x.
  base_link sits at the left end x1 (the simulator's odom -> base_link); joint segment_i moves
  node_{i+1} to l_i along x from node_i (node_0 = base_link), so /crawler/joint_states, whose
  position[i] is the length l_i, poses every node. docs/interfaces.md, "URDF".
    xacro crawler.urdf.xacro segments:=2 length:=1.0
-->
<robot name="crawler" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="segments" default="1"/>
  <xacro:arg name="length" default="1.0"/>
  <xacro:property name="segments" value="$(arg segments)"/>
  <xacro:property name="length" value="$(arg length)"/>
  <xacro:property name="radius" value="0.02"/>

  <xacro:macro name="node" params="name">
    <link name="${name}">
      <visual>
        <geometry>
          <sphere radius="${radius}"/>
        </geometry>
      </visual>
    </link>
  </xacro:macro>

  <xacro:macro name="segment" params="i">
    <xacro:node name="node_${i + 1}"/>
    <joint name="segment_${i}" type="prismatic">
      <parent link="${'base_link' if i == 0 else 'node_%d' % i}"/>
      <child link="node_${i + 1}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <!-- a length, not a displacement: positive, a few times the reference -->
      <limit lower="0.0" upper="${4.0 * length}" effort="1000.0" velocity="1000.0"/>
    </joint>
    <xacro:if value="${i + 1 &lt; segments}">
      <xacro:segment i="${i + 1}"/>
    </xacro:if>
  </xacro:macro>

  <xacro:node name="base_link"/>
  <xacro:segment i="0"/>
</robot>
