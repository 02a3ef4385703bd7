"""Selection methods that SIGKILL their own worker process, as the kernel's OOM killer would, for
tests/py/test_worker_death.py (`--plugin killing_plugins`). Each is truncation until its second
call in a process (a generation after the first checkpoint), when it kills the process it runs in:

- `kills-its-worker`: in every process, so every attempt of its run dies;
- `kills-its-worker-once`: only while the file named by $DEVCOMP_KILL_ONCE does not exist (it creates
  it first), so the run's second attempt goes on to the end.

Each appends "RUN-METHOD PID" of the process it kills to the file named by $DEVCOMP_KILL_LOG.
"""

import os
import signal
from dataclasses import dataclass

from devcomp import selection

_calls = 0


@dataclass(frozen=True)
class KillsItsWorker(selection.Selection):
    def select(self, pool, mu, rng):
        global _calls
        _calls += 1
        if _calls == 2 and self.kill():
            with open(os.environ["DEVCOMP_KILL_LOG"], "a") as log:
                log.write(f"{self.name} {os.getpid()}\n")
            os.kill(os.getpid(), signal.SIGKILL)
        return super().select(pool, mu, rng)

    def kill(self) -> bool:
        return True


@dataclass(frozen=True)
class KillsItsWorkerOnce(KillsItsWorker):
    def kill(self) -> bool:
        try:
            os.close(os.open(os.environ["DEVCOMP_KILL_ONCE"], os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            return False
        return True


selection.register(KillsItsWorker("kills-its-worker"))
selection.register(KillsItsWorkerOnce("kills-its-worker-once"))
