"""`rco.Env`: a Gymnasium environment whose episodes are rco's closed loop.

Each `reset` starts an episode with the environment's settings (route, deficit, seed, LLM-RCO
on or off, camera size, any further `rco run` flags): in this process through the PyO3
extension `rco._native` when it is built (`pip install .`), else in an `rco gym-serve`
subprocess (`backend=` chooses); each `step` sends one control tick's action and reads the
next observation. The reward is the change of the leaderboard's
driving score (route completion × infraction penalty, 0..100), so an episode's return is its
DS; `terminated` follows the leaderboard's end of a route (completed, blocked, off route,
crashed), `truncated` a time limit or `close()`; `info` carries the running scores and the
infractions so far, and at the end rco's whole result (`info["result"]`, the `rco run --json`
object).
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .episode_pipe import BACKENDS, InProcess, Subprocess, load_native

CAMERAS = ("rgb_left", "rgb_front", "rgb_right")
TRUNCATING = {"timeout", "system_timeout", "interrupted"}


def find_binary(binary=None):
    """The `rco` binary: the argument, else `RCO_BIN`, else the repository's
    `target/release/rco` beside this package, else `rco` on the PATH."""
    candidates = [binary, os.environ.get("RCO_BIN")]
    here = Path(__file__).resolve()
    if len(here.parents) > 2:
        candidates.append(str(here.parents[2] / "target" / "release" / "rco"))
    candidates.append(shutil.which("rco"))
    for c in candidates:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return c
    raise FileNotFoundError(
        "no rco binary: build it (scripts/main or cargo build --release), or set RCO_BIN or "
        "Env(binary=...)"
    )


class Env(gym.Env):
    """rco's closed loop as a Gymnasium environment.

    Action: `Box([0, 0, -1], [1, 1, 1])`, `[throttle, brake, steer]` (steer −1 full left).
    Observation (`Dict`): the three painted camera frames (`rgb_left`, `rgb_front`,
    `rgb_right`, uint8 H×W×3), `speed` (m/s), `imu` (CARLA's 7 values), `gnss` (lat, lon,
    alt), `target_point` (the route 10 m ahead, car frame: x forward, y right, m) and
    `command` (CARLA's road option: 1 left, 2 right, 3 straight, 4 lane follow).
    """

    metadata = {"render_modes": []}

    def __init__(self, route="downtown_05", deficit="none", seed=0, rco="off", width=320,
                 height=240, privileged=False, extra_args=(), binary=None, backend="auto"):
        super().__init__()
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, not {backend!r}")
        self._native = load_native() if backend in ("auto", "native") else None
        if backend == "native" and self._native is None:
            raise ImportError("rco._native is not built: `pip install .` in the repository "
                              "(or backend='process' with the rco binary)")
        self.binary = None if self._native is not None else find_binary(binary)
        self.backend = "native" if self._native is not None else "process"
        self.route, self.deficit, self.rco = route, deficit, rco
        self.width, self.height = int(width), int(height)
        self.extra_args = list(extra_args)
        self.privileged = bool(privileged)
        self._seed = int(seed)
        self._proc = None
        self._last_obs = None
        self._last_ds = 0.0
        image = spaces.Box(0, 255, (self.height, self.width, 3), np.uint8)
        # Bounds a car cannot leave: ±100 m/s, ±1000 m/s² or rad/s, the globe, ±1 km.
        self.observation_space = spaces.Dict({
            **{name: image for name in CAMERAS},
            # float64, as rco computes them: an agent fed through Gym sees what it would see
            # through `rco run --agent python:` (rco.leaderboard), to the last bit.
            "speed": spaces.Box(-100.0, 100.0, (1,), np.float64),
            "imu": spaces.Box(-1000.0, 1000.0, (7,), np.float64),
            "gnss": spaces.Box(np.array([-90.0, -180.0, -1e4]), np.array([90.0, 180.0, 1e4]),
                               dtype=np.float64),
            "target_point": spaces.Box(-1000.0, 1000.0, (2,), np.float64),
            "command": spaces.Discrete(4, start=1),
            # Privileged, only when asked for: depth along the optical axis (m) and the
            # object index per pixel (−1 sky).
            **({f"depth_{c[4:]}": spaces.Box(0.0, 1e4, (self.height, self.width), np.float32)
                for c in CAMERAS} if self.privileged else {}),
            **({f"segmentation_{c[4:]}": spaces.Box(-1, 2**31 - 1, (self.height, self.width),
                                                    np.int32)
                for c in CAMERAS} if self.privileged else {}),
        })
        self.last_result = None
        self.action_space = spaces.Box(
            np.array([0.0, 0.0, -1.0], np.float32), np.array([1.0, 1.0, 1.0], np.float32),
            dtype=np.float32)

    # -- the pipe -----------------------------------------------------------------------
    def _start(self):
        flags = ["--route", self.route, "--seed", str(self._seed), "--deficit", self.deficit,
                 "--rco", self.rco, "--width", str(self.width), "--height", str(self.height),
                 *(["--privileged-sensors"] if self.privileged else []), *self.extra_args]
        if self._native is not None:
            self._proc = InProcess(self._native, flags)
        else:
            self._proc = Subprocess(self.binary, flags)

    def _read(self):
        line = self._proc.stdout.readline()
        if not line:
            code = self._proc.wait()
            raise RuntimeError(self._proc.why(code))
        msg = json.loads(line)
        blobs = [self._read_exact(n) for n in msg.get("blobs", [])]
        return msg, blobs

    def _read_exact(self, n):
        data = self._proc.stdout.read(n)
        if data is None or len(data) != n:
            raise RuntimeError("the episode closed the pipe inside a frame")
        return data

    def _send(self, obj):
        self._proc.stdin.write((json.dumps(obj) + "\n").encode())
        self._proc.stdin.flush()

    def _observation(self, msg, blobs):
        obs = {}
        for cam in msg["cameras"]:
            h, w = cam["height"], cam["width"]
            name = CAMERAS[cam["camera"]]
            obs[name] = np.frombuffer(blobs[cam["blob"]], dtype=np.uint8).reshape(h, w, 3).copy()
            if self.privileged:
                depth = np.frombuffer(blobs[cam["depth_blob"]], dtype="<f4").reshape(h, w)
                obs["depth_" + name[4:]] = np.clip(
                    np.nan_to_num(depth, nan=1e4, posinf=1e4), 0.0, 1e4).astype(np.float32)
                obs["segmentation_" + name[4:]] = np.frombuffer(
                    blobs[cam["segmentation_blob"]], dtype="<i4").reshape(h, w).astype(np.int32)
        for name in CAMERAS:
            obs.setdefault(name, np.zeros((self.height, self.width, 3), np.uint8))
            if self.privileged:
                obs.setdefault("depth_" + name[4:], np.zeros((self.height, self.width), np.float32))
                obs.setdefault("segmentation_" + name[4:],
                               np.full((self.height, self.width), -1, np.int32))
        obs["speed"] = np.array([msg["speed_mps"]], np.float64)
        obs["imu"] = np.array(msg["imu"], np.float64)
        obs["gnss"] = np.array(msg["gnss"], np.float64)
        obs["target_point"] = np.array(msg["target_point"], np.float64)
        obs["command"] = int(msg["command"])
        return obs

    @staticmethod
    def _info(msg):
        return {k: msg[k] for k in ("step", "time_s", "route_completion", "infraction_score",
                                    "driving_score", "infractions")}

    # -- Gymnasium ----------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._seed = int(seed)
        self._stop()
        self._start()
        msg, blobs = self._read()
        if msg.get("op") != "obs":
            raise RuntimeError(f"the episode ended before the first observation: {msg}")
        self._last_obs = self._observation(msg, blobs)
        self._last_ds = float(msg["driving_score"])
        info = self._info(msg)
        # The leaderboard's global plan (CARLA's coordinates; rco.leaderboard hands it over).
        info["global_plan"] = msg.get("global_plan")
        return self._last_obs, info

    def step(self, action):
        if self._proc is None:
            raise RuntimeError("step() before reset()")
        a = np.asarray(action, dtype=np.float64).reshape(3)
        self._send({"op": "act", "action": [float(x) for x in a]})
        msg, blobs = self._read()
        if msg["op"] == "obs":
            obs = self._observation(msg, blobs)
            ds = float(msg["driving_score"])
            reward, self._last_ds, self._last_obs = ds - self._last_ds, ds, obs
            return obs, reward, False, False, self._info(msg)
        result = msg["result"]
        self.last_result = result
        self._proc.wait()
        self._proc = None
        reward = float(result["driving_score"]) - self._last_ds
        truncated = result["end_reason"] in TRUNCATING
        info = {"result": result, "route_completion": result["route_completion"],
                "infraction_score": result["infraction_score"],
                "driving_score": result["driving_score"], "infractions": result["infractions"]}
        return self._last_obs, reward, not truncated, truncated, info

    def close(self):
        self._stop()
        super().close()

    def _stop(self):
        """Ends a running episode (scored as interrupted; its result in `last_result`) and
        its process or thread."""
        if self._proc is None:
            return
        proc = self._proc
        try:
            self._send({"op": "close"})
            proc.stdin.close()
            # One more observation may be on its way before the end.
            while True:
                msg, _ = self._read()
                if msg.get("op") == "end":
                    self.last_result = msg["result"]
                    break
            proc.wait(timeout=30)
        except (OSError, ValueError, RuntimeError, subprocess.TimeoutExpired, TimeoutError):
            proc.kill()
        finally:
            self._proc = None
