"""rco's stand-in for CARLA's Python package, used only when `carla` is not installed: the
types a leaderboard agent builds or reads under rco (VehicleControl, Location, Rotation,
Transform). Anything else of CARLA's API is absent here and fails with AttributeError."""

try:
    from carla_types import Location, Rotation, Transform  # noqa: F401
except ImportError:  # beside the rco package (rco.leaderboard) rather than in rco's host
    from rco.carla_types import Location, Rotation, Transform  # noqa: F401


class VehicleControl:
    def __init__(self, throttle=0.0, steer=0.0, brake=0.0, hand_brake=False, reverse=False,
                 manual_gear_shift=False, gear=0):
        self.throttle = throttle
        self.steer = steer
        self.brake = brake
        self.hand_brake = hand_brake
        self.reverse = reverse
        self.manual_gear_shift = manual_gear_shift
        self.gear = gear

    def __repr__(self):
        return (f"VehicleControl(throttle={self.throttle}, steer={self.steer}, "
                f"brake={self.brake})")
