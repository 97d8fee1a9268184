"""A child Python process interrupted with Ctrl-C (SIGINT) one second after it says "started",
and the CPU time it spent after the signal: what the interrupt tests measure "within about one
cell" by, since a loaded machine does not stretch CPU time as it does wall time."""

import os
import resource
import signal
import subprocess
import sys
import textwrap
import time


def cpu_seconds_of(pid):
    """User + system CPU time of a live process, from /proc."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children_cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def interrupt_child(code, *arguments):
    """Runs `code` (indented text, dedented here) with `arguments`, sends SIGINT one second after
    its first line "started", and returns (stdout after that line, stderr, exit code, CPU
    seconds after the signal)."""
    reaped_before = children_cpu_seconds()
    child = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *arguments],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=os.environ)
    try:
        assert child.stdout.readline() == "started\n"
        time.sleep(1.0)
        at_signal = cpu_seconds_of(child.pid)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=600)
    finally:
        child.kill()
        child.wait()
    return out, err, child.returncode, children_cpu_seconds() - reaped_before - at_signal
