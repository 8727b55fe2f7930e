"""rco from Python: a Gymnasium environment over rco's closed loop (`rco.Env`).

The environment drives the `rco` binary (`rco gym-serve`) over a pipe: the same episode, the
same scoring and the same digest as `rco run` for the same seed and actions. See
docs/agents.md in the repository.
"""

from .env import Env, find_binary

__all__ = ["Env", "find_binary"]
