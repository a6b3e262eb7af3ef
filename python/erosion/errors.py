"""The input error of every case, key, value and file the program reads.

It has a module of its own, below everything else, so that the readers and
the checkpoint can raise it without importing the case schema; ``case``
re-exports it (``erosion.case.CaseError`` is the name to catch).
"""


class CaseError(ValueError):
    """A bad case file, key or value (reported without a traceback)."""
