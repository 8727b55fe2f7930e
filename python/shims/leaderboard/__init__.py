"""rco's stand-in for the CARLA leaderboard package (the agent base class only)."""
