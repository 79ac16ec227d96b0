# rosdep keys of crawler_ros that ros/rosdistro does not have (read at commit 8468e88c):
# pip packages, in the layout of rosdistro's own -pip keys (rosdep/python.yaml,
# python3-rosbags-pip). Add this file as a rosdep source before `rosdep install`:
#   echo "yaml file://$PWD/src/crawler_ros/rosdep/crawler_ros.yaml" |
#     sudo tee /etc/ros/rosdep/sources.list.d/50-crawler-ros.list && rosdep update
# test/test_dependencies.py checks it against package.xml and requirements.txt.
python3-cma-pip:
  debian:
    pip:
      packages: [cma]
  fedora:
    pip:
      packages: [cma]
  osx:
    pip:
      packages: [cma]
  rhel:
    pip:
      packages: [cma]
  ubuntu:
    pip:
      packages: [cma]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  fedora:
    pip:
      packages: [distributed]
  osx:
    pip:
      packages: [distributed]
  rhel:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-xarray-pip:
  debian:
    pip:
      packages: [xarray]
  fedora:
    pip:
      packages: [xarray]
  osx:
    pip:
      packages: [xarray]
  rhel:
    pip:
      packages: [xarray]
  ubuntu:
    pip:
      packages: [xarray]
python3-zarr-pip:
  debian:
    pip:
      packages: [zarr]
  fedora:
    pip:
      packages: [zarr]
  osx:
    pip:
      packages: [zarr]
  rhel:
    pip:
      packages: [zarr]
  ubuntu:
    pip:
      packages: [zarr]
