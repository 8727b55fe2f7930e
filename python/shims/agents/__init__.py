"""rco's stand-in for CARLA's `agents` package (only the road options)."""
