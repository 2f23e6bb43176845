"""astsmc_harness: the closed-loop co-simulation of the astsmc-fmu FMUs and the paper's Section 5.

Library use (the same pieces the command line uses)::

    from astsmc_harness import ClosedLoop, load_scenario, run_scenario

    sc = load_scenario("5.2")
    with ClosedLoop() as loop:                       # extracts ./dist/*.fmu once (or ClosedLoop("path/to/dist"))
        for sigma in (0.01, 0.05, 0.1):              # each run after the first: fmi2Reset
            res = run_scenario(loop, sc, "ASTSMC", {"Controller.sigma": sigma})
            print(sigma, res.metrics()["joints"][0]["rms_e_ss"])

Command line: ``astsmc --help`` (the same as ``python -m astsmc_harness --help``).
"""

from .core.closed_loop import ClosedLoop, connections, run_scenario
from .core.errors import FmuCallError, HarnessError, ScenarioError
from .core.metrics import joint_metrics, run_metrics
from .core.results import SimulationResult
from .core.scenario import Experiment, Scenario, list_scenarios, load_scenario

__all__ = [
    "ClosedLoop",
    "Experiment",
    "FmuCallError",
    "HarnessError",
    "Scenario",
    "ScenarioError",
    "SimulationResult",
    "connections",
    "joint_metrics",
    "list_scenarios",
    "load_scenario",
    "run_metrics",
    "run_scenario",
]
