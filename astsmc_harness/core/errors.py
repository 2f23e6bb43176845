"""Exceptions raised by the harness. Each one says which FMU, which call and when."""

from __future__ import annotations

import sys
from collections.abc import Callable

STATUS_NAMES = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}


class HarnessError(Exception):
    """Base class of the harness's own errors."""


class ScenarioError(HarnessError):
    """A scenario file or a parameter override is invalid (unknown name, wrong type, ...)."""


class FmuCallError(HarnessError):
    """An FMI call returned a status worse than ``fmi2Warning`` (or an instance could not be made).

    Attributes: ``component`` (role name, e.g. ``Controller``), ``model`` (FMU model name),
    ``function`` (FMI function), ``status`` (integer status or ``None``), ``time`` (simulation
    time of the call, ``None`` before the first step), ``log`` (the FMU's last log messages).
    """

    def __init__(self, component, model, function, status, time, log=()):
        self.component = component
        self.model = model
        self.function = function
        self.status = status
        self.time = time
        self.log = list(log)
        status_text = STATUS_NAMES.get(status, f"status {status}") if status is not None else "failure"
        when = "during setup" if time is None else f"at t = {time:.9g} s"
        msg = f"{component} ({model}): {function} returned {status_text} {when}"
        if self.log:
            msg += "; FMU log: " + " | ".join(self.log[-5:])
        super().__init__(msg)


class OutputFolderError(HarnessError):
    """An output folder holds results already (and ``--force`` was not given), or may not be emptied."""


def exit_status(command: Callable[[], int]) -> int:
    """A command line's exit status: ``command()``'s, or 2 after printing ``error: ...`` for
    what the user can correct (an invalid scenario, study or option, a missing file)."""
    try:
        return command()
    except (HarnessError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
