"""The rclpy nodes: thin adapters over the core."""
