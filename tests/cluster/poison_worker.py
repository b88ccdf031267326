"""Test-only `dask worker --preload`: the worker process aborts (os.abort, as if its machine
died) when it starts the task of the mesh named by $PCASEG_TEST_POISON, and notes each
abort in $PCASEG_TEST_POISON_LOG. Nothing of it is in the extension."""

import os

from distributed.diagnostics.plugin import WorkerPlugin


class AbortOnPoison(WorkerPlugin):
    def __init__(self, name, log):
        self.prefix, self.log = f"pcaseg-{name}-", log

    def transition(self, key, start, finish, **kwargs):
        if finish == "executing" and str(key).startswith(self.prefix):
            with open(self.log, "a") as fh:
                fh.write(f"{os.getpid()} {key}\n")
            os.abort()


async def dask_setup(worker):
    name = os.environ.get("PCASEG_TEST_POISON")
    if name:
        await worker.plugin_add(AbortOnPoison(name, os.environ["PCASEG_TEST_POISON_LOG"]),
                                name="pcaseg-test-poison")
