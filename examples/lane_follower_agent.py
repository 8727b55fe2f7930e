"""A small leaderboard-style agent for rco, in numpy, with no weights: it shows the agent
API (`rco run --agent python:examples/lane_follower_agent.py:LaneFollower`), not a good
driver.

- Steering follows the route as the leaderboard gives it: the next target point of the
  global plan, reached from GNSS and the compass as TransFuser's route planner does.
- Speed: a cruise speed from the speedometer, lower on the plan's turns.
- The front camera: the road's centre in the lower third of the image (the asphalt's grey)
  nudges the steering toward the middle of the lane, and a large patch unlike the road right
  ahead (a car, a person, a hidden region painted black) brakes.

An optional JSON config (`--agent-config`) may set `cruise_mps` and `log` (a file that gets
one JSON line per step: the timestamp, each sensor's id, frame and shape, and the control).
"""

import json
import math

import numpy as np

import carla
from leaderboard.autonomous_agent import AutonomousAgent, Track

EARTH_RADIUS_M = 6378137.0


def get_entry_point():
    return "LaneFollower"


class LaneFollower(AutonomousAgent):
    def setup(self, path_to_conf_file):
        self.track = Track.SENSORS
        self.config = {"cruise_mps": 6.0, "log": None}
        if path_to_conf_file:
            with open(path_to_conf_file) as f:
                self.config.update(json.load(f))
        self.log = open(self.config["log"], "a") if self.config["log"] else None
        self.target = 0

    def sensors(self):
        return [
            {"type": "sensor.camera.rgb", "x": 1.3, "y": 0.0, "z": 1.4, "roll": 0.0,
             "pitch": 0.0, "yaw": 0.0, "width": 320, "height": 240, "fov": 100, "id": "rgb_front"},
            {"type": "sensor.other.gnss", "x": 0.0, "y": 0.0, "z": 0.0, "id": "gps"},
            {"type": "sensor.other.imu", "x": 0.0, "y": 0.0, "z": 0.0, "roll": 0.0,
             "pitch": 0.0, "yaw": 0.0, "sensor_tick": 0.05, "id": "imu"},
            {"type": "sensor.speedometer", "reading_frequency": 20, "id": "speed"},
        ]

    def run_step(self, input_data, timestamp):
        _, rgb = input_data["rgb_front"]
        _, gps = input_data["gps"]
        _, imu = input_data["imu"]
        _, speed = input_data["speed"]
        speed = speed["speed"]
        compass = imu[-1]
        # GNSS to metres in CARLA's frame (x east, y south), as the leaderboard's agents do.
        pos = np.array([gps[1], -gps[0]]) * math.pi / 180.0 * EARTH_RADIUS_M
        plan = self._global_plan_world_coord_full
        # The next plan point at least 4 m ahead.
        while self.target < len(plan) - 1:
            loc = plan[self.target][0].location
            if math.hypot(loc.x - pos[0], loc.y - pos[1]) > 4.0:
                break
            self.target += 1
        loc = plan[self.target][0].location
        option = int(plan[min(self.target + 8, len(plan) - 1)][1])
        # The heading to the target in CARLA's yaw (clockwise from east) and the car's own.
        want = math.atan2(loc.y - pos[1], loc.x - pos[0])
        have = compass - math.pi / 2.0
        err = (want - have + math.pi) % (2.0 * math.pi) - math.pi
        steer = max(-1.0, min(1.0, 1.6 * err))
        steer += 0.15 * self.lane_centre(rgb)
        cruise = self.config["cruise_mps"] * (0.6 if option in (1, 2) else 1.0)
        blocked = self.blocked_ahead(rgb)
        if blocked or self.target >= len(plan) - 1:
            throttle, brake = 0.0, 1.0
        elif speed < cruise:
            throttle, brake = min(0.75, 0.3 + 0.2 * (cruise - speed)), 0.0
        else:
            throttle, brake = 0.0, min(0.5, 0.2 * (speed - cruise))
        control = carla.VehicleControl(throttle=throttle, steer=max(-1.0, min(1.0, steer)),
                                       brake=brake)
        if self.log:
            self.log.write(json.dumps({
                "timestamp": timestamp,
                "sensors": {k: {"frame": v[0], "shape": list(np.shape(v[1])) if not isinstance(v[1], dict) else None}
                            for k, v in input_data.items()},
                "front_mean": float(rgb[..., :3].mean()),
                "control": [control.throttle, control.brake, control.steer],
                "blocked": bool(blocked),
            }) + "\n")
            self.log.flush()
        return control

    @staticmethod
    def road_mask(rgb):
        bgr = rgb[..., :3].astype(np.int16)
        grey = (np.abs(bgr[..., 0] - bgr[..., 1]) < 12) & (np.abs(bgr[..., 1] - bgr[..., 2]) < 12)
        value = bgr.mean(axis=-1)
        return grey & (value > 15) & (value < 120)

    def lane_centre(self, rgb):
        """Offset of the road's centre below the horizon and above the bonnet, -1 (left) .. 1
        (right)."""
        h, w = rgb.shape[:2]
        mask = self.road_mask(rgb[int(0.62 * h):int(0.90 * h)])
        cols = np.nonzero(mask.any(axis=0))[0]
        if cols.size < w // 8:
            return 0.0
        return float(((cols.min() + cols.max()) / 2.0 - w / 2.0) / (w / 2.0))

    def blocked_ahead(self, rgb):
        """Whether most of the patch right ahead (the lane just in front) is not road."""
        h, w = rgb.shape[:2]
        patch = rgb[int(0.62 * h):int(0.80 * h), int(0.42 * w):int(0.58 * w)]
        return float(self.road_mask(patch).mean()) < 0.35

    def destroy(self):
        if self.log:
            self.log.close()
