"""rco's stand-in for `agents.navigation.local_planner`: the road options only."""

from carla_types import RoadOption  # noqa: F401
