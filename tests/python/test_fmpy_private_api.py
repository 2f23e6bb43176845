"""What the harness takes from fmpy's private API is still there, on a real FMU.

The co-simulation loop (astsmc_harness/core/fmu.py) calls the FMI functions through fmpy's table of
loaded ctypes functions, ``FMU2Slave._functions``, instead of fmpy's wrappers, which cost a
Python call chain, a status check raising fmpy's exception and, for getReal/setReal, new arrays
on every call. The table is private: a new fmpy may rename or drop it without notice. These
tests fail with the attribute and the installed fmpy version, on an instantiated FMU2Slave of
dist/TwoLinkArm.fmu, and make the calls the way the harness makes them.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from astsmc_harness.core.fmu import RAW_FUNCTIONS

SIGNATURES = {  # number of C arguments of each function the harness calls directly
    "fmi2GetReal": 4,
    "fmi2SetReal": 4,
    "fmi2GetInteger": 4,
    "fmi2SetInteger": 4,
    "fmi2GetBoolean": 4,
    "fmi2SetBoolean": 4,
    "fmi2DoStep": 4,
}


def relied_on(attr: str) -> str:
    return (
        f"fmpy {fmpy.__version__}: FMU2Slave.{attr} is what astsmc_harness/core/fmu.py calls directly "
        "(see RAW_FUNCTIONS there); this fmpy changed it: adapt fmu.py or pin the fmpy of requirements.txt"
    )


def function_table(s: FMU2Slave) -> Mapping:
    table = getattr(s, "_functions", None)
    assert isinstance(table, Mapping), relied_on("_functions") + f" (found {type(table).__name__})"
    return table


@pytest.fixture
def slave(dist, tmp_path):
    path = dist / "TwoLinkArm.fmu"
    md = read_model_description(str(path))
    unzip = extract(str(path), unzipdir=str(tmp_path / "TwoLinkArm"))
    s = FMU2Slave(
        guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe"
    )
    s.instantiate()
    try:
        yield s, md
    finally:
        s.freeInstance()


def test_every_function_the_harness_calls_is_named_here():
    assert set(RAW_FUNCTIONS) == set(SIGNATURES), "RAW_FUNCTIONS in fmu.py and this test disagree"


def test_the_function_table_has_each_function_callable_with_its_c_signature(slave):
    s, _ = slave
    table = function_table(s)
    for name in RAW_FUNCTIONS:
        assert name in table, relied_on(f"_functions[{name!r}]") + " (missing)"
        fn = table[name]
        assert callable(fn), relied_on(f"_functions[{name!r}]") + f" (not callable: {type(fn).__name__})"
        # The harness passes Python floats and ints: ctypes converts them only with argtypes set.
        argtypes = getattr(fn, "argtypes", None)
        assert argtypes is not None and len(argtypes) == SIGNATURES[name], (
            relied_on(f"_functions[{name!r}].argtypes") + f" (argtypes {argtypes!r})"
        )
        assert getattr(fn, "restype", None) is ctypes.c_int, (
            relied_on(f"_functions[{name!r}].restype") + f" (restype {getattr(fn, 'restype', None)!r}, not the status)"
        )
    assert getattr(s, "component", None) is not None, relied_on("component") + " (the fmi2Component handle)"


def test_the_raw_calls_work_as_the_harness_makes_them(slave):
    s, md = slave
    fn, c = function_table(s), s.component
    by_name = {v.name: v for v in md.modelVariables}
    # An Integer parameter, set before initialization as FmuComponent.set_values does.
    vr_seed = (ctypes.c_uint * 1)(by_name["seed"].valueReference)
    status = fn["fmi2SetInteger"](c, vr_seed, 1, (ctypes.c_int * 1)(7))
    assert status == 0, relied_on("_functions['fmi2SetInteger']") + f" (status {status})"
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    seed = (ctypes.c_int * 1)(-1)
    status = fn["fmi2GetInteger"](c, vr_seed, 1, seed)
    assert status == 0, relied_on("_functions['fmi2GetInteger']") + f" (status {status})"
    assert seed[0] == 7, "fmi2GetInteger did not read back what fmi2SetInteger set"
    s.exitInitializationMode()

    # Reals into and out of NumPy buffers, as FmuComponent.real_reader/real_writer do.
    tau = ["tau[1]", "tau[2]"]
    vr_in = (ctypes.c_uint * 2)(*[by_name[n].valueReference for n in tau])
    src = np.array([0.25, -0.5])
    status = fn["fmi2SetReal"](c, vr_in, 2, src.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    assert status == 0, relied_on("_functions['fmi2SetReal']") + f" (status {status})"
    back = np.full(2, np.nan)
    status = fn["fmi2GetReal"](c, vr_in, 2, back.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    assert status == 0, relied_on("_functions['fmi2GetReal']") + f" (status {status})"
    assert back.tolist() == src.tolist(), "fmi2GetReal did not read back what fmi2SetReal set"

    # One step with Python floats, as FmuComponent.stepper does; the arm moves under the torque.
    q = ["q_true[1]", "q_true[2]"]
    vr_q = (ctypes.c_uint * 2)(*[by_name[n].valueReference for n in q])
    before, after = np.zeros(2), np.zeros(2)
    fn["fmi2GetReal"](c, vr_q, 2, before.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    status = fn["fmi2DoStep"](c, 0.0, 1e-3, 1)
    assert status == 0, relied_on("_functions['fmi2DoStep']") + f" (status {status})"
    fn["fmi2GetReal"](c, vr_q, 2, after.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    assert np.all(np.isfinite(after)) and not np.array_equal(before, after), (before, after)

    s.terminate()
