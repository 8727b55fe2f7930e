"""The few CARLA types rco's agent host hands to a leaderboard agent (poses of the global
plan, road options), for agents run without CARLA's Python package. Coordinates are CARLA's:
x forward/east, y right/south (left-handed), yaw in degrees clockwise from +x."""

import enum
import math


class RoadOption(enum.IntEnum):
    """CARLA's high-level command (agents.navigation.local_planner.RoadOption)."""

    VOID = -1
    LEFT = 1
    RIGHT = 2
    STRAIGHT = 3
    LANEFOLLOW = 4
    CHANGELANELEFT = 5
    CHANGELANERIGHT = 6


def road_option(value):
    try:
        from agents.navigation.local_planner import RoadOption as Real

        return Real(value)
    except Exception:  # noqa: BLE001 - the shim's own enum is the fallback
        return RoadOption(value)


class Location:
    def __init__(self, x=0.0, y=0.0, z=0.0):
        self.x, self.y, self.z = float(x), float(y), float(z)

    def distance(self, other):
        return math.sqrt((self.x - other.x) ** 2 + (self.y - other.y) ** 2 + (self.z - other.z) ** 2)

    def __repr__(self):
        return f"Location(x={self.x:.2f}, y={self.y:.2f}, z={self.z:.2f})"


class Rotation:
    def __init__(self, pitch=0.0, yaw=0.0, roll=0.0):
        self.pitch, self.yaw, self.roll = float(pitch), float(yaw), float(roll)

    def __repr__(self):
        return f"Rotation(pitch={self.pitch:.1f}, yaw={self.yaw:.1f}, roll={self.roll:.1f})"


class Transform:
    def __init__(self, location=None, rotation=None):
        self.location = location or Location()
        self.rotation = rotation or Rotation()

    def __repr__(self):
        return f"Transform({self.location}, {self.rotation})"
