"""rco's stand-in for `leaderboard.autonomous_agent`, used when the leaderboard is not
installed: the `AutonomousAgent` base class with the leaderboard's calling convention
(`__init__(path_to_conf_file)` calls `setup`; `set_global_plan` keeps the full plan and a
downsampled one in `_global_plan` / `_global_plan_world_coord`) and `Track`."""

import enum
import math

import carla


class Track(enum.Enum):
    SENSORS = "SENSORS"
    MAP = "MAP"


class AutonomousAgent:

    def __init__(self, path_to_conf_file, *args, **kwargs):
        self.track = Track.SENSORS
        self._global_plan = None
        self._global_plan_world_coord = None
        self.wallclock_t0 = None
        self.setup(path_to_conf_file)

    def setup(self, path_to_conf_file):
        pass

    def sensors(self):
        return []

    def run_step(self, input_data, timestamp):
        return carla.VehicleControl(throttle=0.0, steer=0.0, brake=1.0)

    def destroy(self):
        pass

    def set_global_plan(self, global_plan_gps, global_plan_world_coord):
        # As the leaderboard: keep the points where the road option changes and one every
        # 50 points in between (about every 50 m of rco's 1-m plan).
        ids = _downsample(global_plan_world_coord, 50)
        self._global_plan_world_coord = [
            (global_plan_world_coord[i][0], global_plan_world_coord[i][1]) for i in ids
        ]
        self._global_plan = [global_plan_gps[i] for i in ids]
        self._global_plan_full = global_plan_gps
        self._global_plan_world_coord_full = global_plan_world_coord


def _downsample(route, sample_factor):
    ids = []
    prev_option = None
    dist = 0.0
    for i, (transform, option) in enumerate(route):
        if i == 0 or i == len(route) - 1 or option != prev_option:
            ids.append(i)
            dist = 0.0
        else:
            loc, prev = transform.location, route[i - 1][0].location
            dist += math.hypot(loc.x - prev.x, loc.y - prev.y)
            if dist >= sample_factor:
                ids.append(i)
                dist = 0.0
        prev_option = option
    return ids
