"""rco's stand-in for CARLA's `agents.navigation` (only the road options)."""
