"""Exceptions raised by the harness. Each one says which FMU, which call and when."""

from __future__ import annotations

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
