<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>crawler_ros</name>
  <version>0.1.0</version>
  <description>
    One-dimensional crawling robots on directional friction substrates (after Gidoni, Noselli and
    DeSimone, "Crawling on directional surfaces", 2014): a ROS-free simulation core and rclpy nodes
    for gait generation, simulation, estimation and recording.
  </description>
  <maintainer email="crawler_ros@example.com">crawler_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every key is a rosdep key (ros/rosdistro: jazzy/distribution.yaml for the ROS packages,
       rosdep/python.yaml for the rest); test/test_dependencies.py checks the imports against
       them. docs/interfaces.md lists where each key was found. -->

  <!-- ROS -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- interfaces -->
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <!-- the launch file's rviz:=true -->
  <exec_depend>rviz2</exec_depend>
  <!-- Python libraries -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- no Ubuntu package: rosdep installs it with pip -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- crawler sweep: Sobol samples, the progress bar -->
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- crawler sweep: no key in rosdistro yet (docs/interfaces.md): named as the pip keys are,
       to be contributed to rosdep/python.yaml; until then `pip install -r requirements.txt` -->
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-xarray-pip</exec_depend>
  <exec_depend>python3-zarr-pip</exec_depend>
  <!-- pip too: mcap-ros2-support, and the mcap library it depends on (mcap has no key of
       its own in rosdistro: docs/interfaces.md, Dependencies) -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- pycma: rosdistro has no key for it; the -pip convention, as for rosbags -->
  <exec_depend>python3-cma-pip</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>xacro</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
