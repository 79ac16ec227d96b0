"""Crawling robots on directional friction substrates: a ROS-free core and rclpy nodes."""
