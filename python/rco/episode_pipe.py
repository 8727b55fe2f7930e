"""Where `rco.Env`'s episode runs: in this process (`rco._native`, the PyO3 extension built
by `pip install .`) or in an `rco gym-serve` subprocess. Both speak the same protocol over a
pair of byte streams, parse the same flags with the same code and run the same closed loop;
`Env` reads `stdout` and writes `stdin` the same way for either.
"""

import atexit
import importlib.machinery
import importlib.util
import os
import subprocess
import weakref

BACKENDS = ("auto", "native", "process")

# In-process episodes still running: stopped before the interpreter exits, so that no
# episode thread is rendering while the process tears its libraries down.
_RUNNING = weakref.WeakSet()


@atexit.register
def _stop_running_episodes():
    for episode in list(_RUNNING):
        episode.kill()


def load_native():
    """The extension module, or None when it is not built. `RCO_NATIVE_LIB` names a built
    library to load instead of the installed one (the tests load the one cargo built)."""
    path = os.environ.get("RCO_NATIVE_LIB")
    if path:
        loader = importlib.machinery.ExtensionFileLoader("rco._native", path)
        spec = importlib.util.spec_from_file_location("rco._native", path, loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        return module
    try:
        from . import _native
    except ImportError:
        return None
    return _native


class InProcess:
    """The episode on a thread of this process, over two pipes."""

    def __init__(self, native, flags):
        self._episode = native.serve(list(flags))
        observations, actions = self._episode.take_fds()
        self.stdout = os.fdopen(observations, "rb")
        self.stdin = os.fdopen(actions, "wb")
        self.failure = None
        _RUNNING.add(self)

    def wait(self, timeout=None):
        """Waits for the episode's thread; 0 when it ran, 1 when it could not (`failure`
        says why)."""
        self.failure = self._episode.join(timeout) or self.failure
        _RUNNING.discard(self)
        self._close_pipes()
        return 0 if self.failure is None else 1

    def kill(self):
        """Closes both pipes: the episode stops after its tick (a thread cannot be killed)."""
        self._close_pipes()
        try:
            self.wait(30.0)
        except TimeoutError:
            self.failure = "the episode did not stop within 30 s of its pipes closing"
            _RUNNING.discard(self)

    def _close_pipes(self):
        for f in (self.stdin, self.stdout):
            try:
                f.close()
            except OSError:
                pass

    def why(self, code):
        return self.failure or f"the episode ended without a result (status {code})"


class Subprocess:
    """The episode in an `rco gym-serve` subprocess."""

    def __init__(self, binary, flags):
        self._proc = subprocess.Popen([binary, "gym-serve", *flags], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE)
        self.stdout, self.stdin = self._proc.stdout, self._proc.stdin

    def wait(self, timeout=None):
        return self._proc.wait(timeout=timeout)

    def kill(self):
        self._proc.kill()
        self._proc.wait()

    @staticmethod
    def why(code):
        return f"rco gym-serve ended without a result (exit status {code}); its stderr says why"
