"""CPU time of a process from Linux /proc, for the benchmarks and the soak."""

import os

#: clock ticks per second of /proc/<pid>/stat's times
CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    """
    Return the CPU seconds (user + system, every thread) process ``pid`` used so far.

    None when it is gone or /proc is not there (not Linux).  The command
    name in the stat line may hold spaces and parentheses: the fields are
    read after its last ')'.
    """
    try:
        with open(f'/proc/{pid}/stat', encoding='utf-8', errors='replace') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / CLK_TCK
