"""Times rco.Env on both backends, alternating: reset, then 200 steps of constant throttle
(10 s of game time) on the default route; prints the seconds and the final digests (which must
agree). Run with the repository's python/ on PYTHONPATH and the extension installed or named by
RCO_NATIVE_LIB, e.g.
    RCO_NATIVE_LIB=target/release/examples/librco_native.so PYTHONPATH=python \\
        .cache/pyenv/bin/python scripts/bench-env-backends.py
"""
import json
import time

import numpy as np
import rco
out = {}
for backend in ["native", "process", "native", "process"]:
    env = rco.Env(backend=backend)
    t0 = time.perf_counter()
    env.reset(seed=0)
    t1 = time.perf_counter()
    for i in range(200):
        env.step(np.array([0.5, 0.0, 0.0], np.float32))
    t2 = time.perf_counter()
    env.close()
    out.setdefault(backend, []).append({"reset_s": round(t1 - t0, 2), "steps_s": round(t2 - t1, 2),
                                        "digest": env.last_result["digest"][:12]})
print(json.dumps(out))
