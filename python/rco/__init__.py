"""rco from Python: a Gymnasium environment over rco's closed loop (`rco.Env`).

The environment runs rco's closed loop in this process through the PyO3 extension
`rco._native` (built by `pip install .`), or drives the `rco` binary (`rco gym-serve`) in a
subprocess: either way over a pipe with one protocol, the same episode, the same scoring and
the same digest as `rco run` for the same seed and actions. See
docs/agents.md in the repository.
"""

from .env import Env, find_binary

__all__ = ["Env", "find_binary"]
