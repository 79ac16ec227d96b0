"""The physics core: friction, bodies, strokes, exact balance and integration, theory (no ROS)."""
