"""rco's host for a Python driving agent written for the CARLA leaderboard's agent API.

`rco run --agent python:PATH/agent.py:ClassName` starts this script in a Python process of
the user's choosing and talks to it over stdin/stdout: one JSON line per message, camera
images as raw bytes after the line that announces them. The agent's own prints go to stderr
(stdout is the protocol). The leaderboard's calls are made in its order: the class is built
with the config path (``__init__(path_to_conf_file)`` as the leaderboard's agents take it, or
``__init__()`` then ``setup(path)``), ``sensors()``, ``set_global_plan(gps, world)``, then
``run_step(input_data, timestamp)`` each control tick and ``destroy()`` at the end.

A failure in the agent's code is answered with its traceback; rco then ends the episode with
the leaderboard's status ``Failed - Agent crashed`` and keeps the traceback in the result.
"""

import importlib.util
import inspect
import json
import math
import os
import sys
import traceback

PROTOCOL = 1


def main():
    # The protocol keeps the real stdout; anything the agent prints goes to stderr.
    proto_out = os.fdopen(os.dup(1), "wb", buffering=0)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    proto_in = os.fdopen(os.dup(0), "rb", buffering=0)
    host = Host(proto_in, proto_out)
    host.serve()


class Host:
    def __init__(self, inp, out):
        self.inp = inp
        self.out = out
        self.agent = None
        self.np = None
        self.shim = None

    def send(self, obj):
        self.out.write((json.dumps(obj) + "\n").encode())

    def read_exact(self, n):
        chunks = []
        while n > 0:
            b = self.inp.read(n)
            if not b:
                raise EOFError("rco closed the pipe")
            chunks.append(b)
            n -= len(b)
        return b"".join(chunks)

    def read_line(self):
        buf = bytearray()
        while True:
            b = self.inp.read(1)
            if not b:
                return None
            if b == b"\n":
                return bytes(buf)
            buf += b

    def serve(self):
        while True:
            line = self.read_line()
            if line is None:
                return
            msg = json.loads(line)
            op = msg.get("op")
            blobs = [self.read_exact(n) for n in msg.get("blobs", [])]
            try:
                reply = getattr(self, "op_" + op)(msg, blobs)
                reply["ok"] = True
            except Exception as e:  # noqa: BLE001 - the agent's failure is reported, not raised
                reply = {"ok": False, "error": _agent_traceback(e)}
            self.send(reply)
            if op == "destroy":
                return

    def op_hello(self, msg, blobs):
        return {"protocol": PROTOCOL, "python": sys.version.split()[0]}

    def op_setup(self, msg, blobs):
        # The shims (a minimal `leaderboard.autonomous_agent` and `carla`) come after the
        # user's own path, so a real CARLA or leaderboard install wins.
        sys.path.append(msg["shims"])
        try:
            import numpy as np
        except ImportError as e:
            raise RuntimeError(
                "the leaderboard's agent API hands images as numpy arrays: install numpy "
                "in the Python that runs the agent (rco's --agent-python)"
            ) from e
        self.np = np
        path = msg["path"]
        sys.path.insert(0, os.path.dirname(os.path.abspath(path)))
        spec = importlib.util.spec_from_file_location("rco_user_agent", path)
        if spec is None or spec.loader is None:
            raise ImportError(f"cannot load {path} as a Python module")
        module = importlib.util.module_from_spec(spec)
        sys.modules["rco_user_agent"] = module
        spec.loader.exec_module(module)
        cls_name = msg["class"]
        if not cls_name:
            cls_name = getattr(module, "get_entry_point", lambda: None)()
            if not cls_name:
                raise AttributeError(
                    f"{path} names no class: give python:{path}:ClassName or define "
                    "get_entry_point() as the leaderboard's agents do"
                )
        cls = getattr(module, cls_name, None)
        if cls is None:
            raise AttributeError(f"{path} has no class {cls_name}")
        config = msg.get("config") or ""
        self.agent = _construct(cls, config)
        sensors = self.agent.sensors()
        return {"sensors": [dict(s) for s in sensors], "class": cls.__name__}

    def op_set_global_plan(self, msg, blobs):
        from carla_types import Location, Rotation, Transform, road_option

        gps = [
            ({"lat": lat, "lon": lon, "z": z}, road_option(cmd))
            for lat, lon, z, cmd in msg["gps"]
        ]
        world = [
            (Transform(Location(x, y, z), Rotation(yaw=yaw)), road_option(cmd))
            for x, y, z, yaw, cmd in msg["world"]
        ]
        setter = getattr(self.agent, "set_global_plan", None)
        if setter is not None:
            setter(gps, world)
        return {"had_setter": setter is not None}

    def op_run_step(self, msg, blobs):
        np = self.np
        frame = msg["frame"]
        data = {}
        for s in msg["sensors"]:
            kind = s["kind"]
            if kind == "image":
                arr = np.frombuffer(blobs[s["blob"]], dtype=np.uint8)
                value = arr.reshape(s["height"], s["width"], 4).copy()
            elif kind == "array":
                value = np.asarray(s["values"], dtype=np.float64)
            else:
                value = s["value"]
            data[s["id"]] = (s.get("frame", frame), value)
        control = self.agent.run_step(data, msg["timestamp"])
        return {"control": _control_dict(control)}

    def op_destroy(self, msg, blobs):
        destroy = getattr(self.agent, "destroy", None)
        if destroy is not None:
            destroy()
        return {}


def _construct(cls, config):
    """Builds the agent as the leaderboard does and makes sure `setup(config)` ran once:
    leaderboard 1.0's base class takes the config path in `__init__` and calls `setup`;
    2.0's takes `(carla_host, carla_port)` and the evaluator calls `setup`; a plain class
    takes nothing."""
    own = cls.__dict__.get("setup")
    original = getattr(cls, "setup", None)
    if original is None:
        raise AttributeError(f"{cls.__name__} has no setup(path_to_conf_file)")
    called = []

    def recording_setup(self, *args, **kwargs):
        called.append(True)
        return original(self, *args, **kwargs)

    cls.setup = recording_setup
    try:
        required = [
            p
            for p in inspect.signature(cls).parameters.values()
            if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.default is p.empty
        ]
        if len(required) == 0:
            agent = cls()
        elif len(required) == 1:
            agent = cls(config)
        else:
            agent = cls("localhost", 2000)
    finally:
        if own is not None:
            cls.setup = own
        else:
            del cls.setup
    if not called:
        agent.setup(config)
    return agent


def _agent_traceback(e):
    """The traceback without the host's own frames (the user's code is what failed)."""
    tb = e.__traceback__
    while tb is not None and tb.tb_frame.f_code.co_filename == __file__:
        tb = tb.tb_next
    return "".join(traceback.format_exception(type(e), e, tb))


def _control_dict(control):
    if isinstance(control, dict):
        get = control.get
    else:
        def get(k, d=None):
            return getattr(control, k, d)
    out = {}
    for key in ("throttle", "brake", "steer"):
        v = get(key, 0.0)
        v = float(v if v is not None else 0.0)
        if not math.isfinite(v):
            raise ValueError(f"run_step returned a control with {key} = {v}")
        out[key] = v
    out["hand_brake"] = bool(get("hand_brake", False))
    out["reverse"] = bool(get("reverse", False))
    return out


if __name__ == "__main__":
    main()
