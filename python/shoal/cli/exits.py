"""The exit codes of the ``shoal`` command (README, "Exit codes and run folders"), and how it ends on Ctrl-C."""

#: Everything asked was done.
OK = 0
#: Some run of a sweep or a comparison failed (recorded in its results), or an output could not be written.
RUN_FAILED = 1
#: Bad input: a scenario, sweep or argument that cannot be used. Nothing was written.
BAD_INPUT = 2
#: A run diverged: the engine stopped it when its state stopped being finite (its folder says where).
DIVERGED = 3
#: An error inside Shoal itself (a bug: please report it with the command that gave it).
INTERNAL = 70
#: Interrupted (Ctrl-C, SIGINT): whatever was being written was not put in place.
INTERRUPTED = 130


def ignore_further_interrupts() -> None:
    """Once interrupted, the program ends at once and cleanly: whatever it was writing is already
    removed, and a second Ctrl-C while it exits (during the interpreter's shutdown, when Python has put
    SIGINT's default back) would end it by the signal instead of exit 130, or with a traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
