"""The input error of every case, key, value and file the program reads.

It has a module of its own, below everything else, so that the readers and
the checkpoint can raise it without importing the case schema; ``case``
re-exports it (``erosion.case.CaseError`` is the name to catch).
"""


class CaseError(ValueError):
    """A bad case file, key or value (reported without a traceback)."""


class MachineError(Exception):
    """A fault of the machine, not of the input: a full or read-only disk, a folder
    that is gone or cannot be written, another process writing into the same folder.

    The message names the path and the cause; the command lines report it without a
    traceback and exit with status 4 (:data:`EXIT_MACHINE`)."""


class FolderBusy(MachineError):
    """Another process holds the lock of an output folder (erosion.io.lock)."""


#: exit status of a command line stopped by a MachineError
EXIT_MACHINE = 4
