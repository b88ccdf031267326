"""This process's child processes, read from /proc (no psutil): a forked worker left
running, or a zombie never collected, is one (the core tests and the Blender tests)."""

import os


def children():
    """The pids of this process's child processes (Linux; [] where /proc is absent)."""
    me, found = os.getpid(), []
    if not os.path.isdir("/proc"):
        return found
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == me:  # the field after the state: ppid
            found.append(int(entry))
    return found
