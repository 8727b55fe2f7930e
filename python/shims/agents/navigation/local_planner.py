"""rco's stand-in for `agents.navigation.local_planner`: the road options only."""

try:
    from carla_types import RoadOption  # noqa: F401
except ImportError:  # beside the rco package (rco.leaderboard) rather than in rco's host
    from rco.carla_types import RoadOption  # noqa: F401
