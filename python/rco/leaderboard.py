"""A leaderboard agent (`setup`, `sensors`, `set_global_plan`, `run_step`) driven inside
`rco.Env`: the agent's `input_data` is built from the environment's observations exactly as
`rco run --agent python:FILE:Class` builds it (the rig camera nearest each requested yaw, BGRA
at the requested size, CARLA's speedometer, IMU and GNSS), so one agent runs through either
interface with the same inputs.
"""

import numpy as np

from .carla_types import Location, Rotation, Transform, road_option

#: rco's rig in CARLA's yaw (degrees): left, front, right.
RIG_YAWS = {"rgb_left": -60.0, "rgb_front": 0.0, "rgb_right": 60.0}
CAMERA_YAW_TOLERANCE_DEG = 20.0


def global_plan(plan):
    """The leaderboard's two plans from `info["global_plan"]` of `Env.reset`."""
    gps = [({"lat": lat, "lon": lon, "z": z}, road_option(cmd)) for lat, lon, z, cmd in plan["gps"]]
    world = [(Transform(Location(x, y, z), Rotation(yaw=yaw)), road_option(cmd))
             for x, y, z, yaw, cmd in plan["world"]]
    return gps, world


def _gap(a, b):
    d = (a - b) % 360.0
    return min(d, 360.0 - d)


def _camera_for(spec):
    yaw = float(spec.get("yaw", 0.0))
    name = min(RIG_YAWS, key=lambda n: _gap(RIG_YAWS[n], yaw))
    if _gap(RIG_YAWS[name], yaw) > CAMERA_YAW_TOLERANCE_DEG:
        raise ValueError(f"camera {spec.get('id')!r} looks at yaw {yaw:.0f}°, more than "
                         f"{CAMERA_YAW_TOLERANCE_DEG:.0f}° from every camera of rco's rig")
    return name


def _bgra(rgb, width, height):
    h, w = rgb.shape[:2]
    ys = (np.arange(height) * h) // height
    xs = (np.arange(width) * w) // width
    out = np.empty((height, width, 4), np.uint8)
    out[..., :3] = rgb[ys][:, xs][..., ::-1]
    out[..., 3] = 255
    return out


def input_data(sensors, obs, step):
    """One `run_step`'s `input_data` from an observation of `rco.Env`."""
    data = {}
    for s in sensors:
        kind, sid = s["type"], s["id"]
        if kind == "sensor.camera.rgb":
            value = _bgra(obs[_camera_for(s)], int(s["width"]), int(s["height"]))
        elif kind == "sensor.speedometer":
            value = {"speed": float(obs["speed"][0])}
        elif kind == "sensor.other.imu":
            value = np.asarray(obs["imu"], np.float64)
        elif kind == "sensor.other.gnss":
            value = np.asarray(obs["gnss"], np.float64)
        else:
            raise ValueError(f"sensor {sid!r} is a {kind}, which rco does not offer")
        data[sid] = (step, value)
    return data


def _control(c):
    get = c.get if isinstance(c, dict) else (lambda k, d=None: getattr(c, k, d))
    brake = 1.0 if get("hand_brake", False) else float(get("brake", 0.0) or 0.0)
    return [min(max(float(get("throttle", 0.0) or 0.0), 0.0), 1.0), min(max(brake, 0.0), 1.0),
            min(max(float(get("steer", 0.0) or 0.0), -1.0), 1.0)]


def drive(agent, env, seed=None, max_steps=None):
    """Drives `agent` (built and set up) in `env` until the episode ends or `max_steps`
    steps (then `env.close()`); returns the episode's result (`env.last_result`)."""
    sensors = [dict(s) for s in agent.sensors()]
    obs, info = env.reset(seed=seed)
    if hasattr(agent, "set_global_plan") and info.get("global_plan") is not None:
        agent.set_global_plan(*global_plan(info["global_plan"]))
    step = 0
    while max_steps is None or step < max_steps:
        control = agent.run_step(input_data(sensors, obs, step), info["time_s"])
        obs, _, terminated, truncated, info = env.step(
            np.asarray(_control(control), np.float64))
        step += 1
        if terminated or truncated:
            break
    else:
        env.close()
    return env.last_result
