"""SSP 1.0 archives of the closed loop, one per robot scenario (5.2, 5.3, 5.4, and the
N-joint arms' ``beyond-*`` scenarios).

Each ``dist/<scenario>.ssp`` (``dist/<Robot>/<scenario>.ssp`` for a scenario naming a
``robot``, with that robot's FMUs) holds:

* ``SystemStructure.ssd``: one ``ssd:System`` with three ``ssd:Component`` elements
  (``Trajectory``, ``Controller``, ``Plant``; sources ``resources/<Model>.fmu``), their
  connectors (every Real output, and the inputs that are connected), the connections by
  variable name with ``startElement`` *and* ``endElement`` on every one and no
  ``LinearTransformation``, one ``ssd:ParameterBinding`` per component pointing at its
  parameter set, and ``ssd:DefaultExperiment`` (start, stop) whose annotation
  ``com.opensimulationplatform`` gives the fixed step (libcosim reads its step from there).
* ``resources/<Component>.ssv``: the component's parameters for the scenario's SSP run
  (``[ssp] run`` in the scenario file), with plain variable names (``theta[1]``).
* ``resources/*.fmu``: the three FMUs as built (a robot's plant keeps its file name,
  ``resources/PandaArm.fmu``).

Choices forced by the consumers (read from their sources):

* Prefixes are literal ``ssd:``/``ssc:``/``ssv:`` (libcosim matches element names with the
  prefix as text).
* Enumeration parameters are written as ``ssv:Integer`` with the item's number: libcosim's
  parser stops on ``ssv:Enumeration``, and both libcosim and fmpy set an FMI enumeration
  through its integer value.
* Only connected inputs get a connector: fmpy's ``simulate_ssp`` looks up a source for every
  input connector.
* The SSD, its system and its components are named with identifiers
  (``[A-Za-z_][A-Za-z0-9_]*``, :func:`ssd_name`: ``astsmc_5_2_robustness``): OMSimulator's
  import refuses any other name ("not a valid ident"). Connector names are the FMUs' own
  variable names (``q[1]``), as they must be. The archive's file name keeps the slug.
* fmpy's ``simulate_ssp`` reads no ``DefaultExperiment`` either: without arguments it runs
  from 0 to 1 s in steps of 10 ms with every FMU's defaults, which the FMUs accept (the
  controller takes the 1 ms samples each 10 ms step spans).
* fmpy applies no parameter binding from the SSD (only a parameter set passed to
  ``simulate_ssp``), so :func:`fmpy_parameter_set` builds that set from the archive's own
  ``.ssv`` files, with names prefixed by the component (``Controller.sigma``).

Command line (used by ``build-fmu.sh``)::

    python -m astsmc_harness ssp [--fmu-dir dist] [--out dist] [scenario ...]
    python -m astsmc_harness ssp --dist dist   # what build-fmu.sh runs
    python -m astsmc_harness ssp --robot Panda --fmu-dir dist/Panda   # dist/Panda/closed-loop.ssp
    python tools/build_ssp.py ...            # the same
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import zipfile
from collections.abc import Iterable
from pathlib import Path

from lxml import etree

from .closed_loop import ROLES, connections
from .fmu import ModelInfo
from .paths import dist_dir, fmu_paths, robot_dir
from .scenario import Scenario, list_scenarios, load_scenario, scenario_from_dict

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
SYSTEM_NAME = "ClosedLoop"
IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def ssd_name(scenario: Scenario) -> str:
    """The SSD's name for a scenario: ``astsmc_<slug>`` made an identifier (``astsmc_5_2_robustness``)."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", f"astsmc_{scenario.slug}")
    assert IDENT.match(name), name
    return name


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _real(x: float) -> str:
    return repr(float(x))  # shortest text that reads back to the same double


def ssv_document(name: str, info: ModelInfo, values: dict) -> bytes:
    """A ``ssv:ParameterSet`` for resolved ``{variable: value}`` of one component."""
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]})
    root.set("version", "1.0")
    root.set("name", name)
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    for var, value in values.items():
        v = info.variables[var]
        p = etree.SubElement(params, _q("ssv", "Parameter"))
        p.set("name", var)
        if v.type == "Real":
            etree.SubElement(p, _q("ssv", "Real")).set("value", _real(value))
        elif v.type in ("Integer", "Enumeration"):
            etree.SubElement(p, _q("ssv", "Integer")).set("value", str(int(value)))
        elif v.type == "Boolean":
            etree.SubElement(p, _q("ssv", "Boolean")).set("value", "true" if value else "false")
        else:
            raise ValueError(f"{name}.{var}: type {v.type} cannot go into a parameter set")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _description(scenario: Scenario) -> str:
    if scenario.robot is None:
        return f"Section {scenario.id} of the ASTSMC paper: {scenario.title}"
    return f"{scenario.id} (beyond the ASTSMC paper): {scenario.title}"


def ssd_document(scenario: Scenario, infos: dict[str, ModelInfo], ssv_names: dict[str, str]) -> bytes:
    exp = scenario.experiment
    conns = connections(infos)
    connected_inputs = {(c.target, c.input) for c in conns}
    root = etree.Element(
        _q("ssd", "SystemStructureDescription"),
        nsmap={"ssd": NS["ssd"], "ssc": NS["ssc"], "ssv": NS["ssv"], "osp": OSP_NS},
    )
    root.set("version", "1.0")
    root.set("name", ssd_name(scenario))
    root.set("description", _description(scenario))
    root.set("generationTool", "astsmc_harness")
    system = etree.SubElement(root, _q("ssd", "System"))
    system.set("name", SYSTEM_NAME)
    system.set("description", " -> ".join(infos[r].model for r in ROLES[:2]) + f" <-> {infos['Plant'].model}")
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    for role in ROLES:
        info = infos[role]
        comp = etree.SubElement(elements, _q("ssd", "Component"))
        comp.set("name", role)
        comp.set("type", "application/x-fmu-sharedlibrary")
        comp.set("source", f"resources/{info.path.name}")
        comp.set("implementation", "CoSimulation")
        connectors = etree.SubElement(comp, _q("ssd", "Connectors"))
        for name in info.names("input"):
            if (role, name) in connected_inputs:
                c = etree.SubElement(connectors, _q("ssd", "Connector"))
                c.set("name", name)
                c.set("kind", "input")
                etree.SubElement(c, _q("ssc", "Real"))
        for name in info.names("output"):
            c = etree.SubElement(connectors, _q("ssd", "Connector"))
            c.set("name", name)
            c.set("kind", "output")
            etree.SubElement(c, _q("ssc", "Real"))
        if role in ssv_names:
            bindings = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
            b = etree.SubElement(bindings, _q("ssd", "ParameterBinding"))
            b.set("type", "application/x-ssp-parameter-set")
            b.set("source", ssv_names[role])
    cons = etree.SubElement(system, _q("ssd", "Connections"))
    for c in conns:
        e = etree.SubElement(cons, _q("ssd", "Connection"))
        e.set("startElement", c.source)
        e.set("startConnector", c.output)
        e.set("endElement", c.target)
        e.set("endConnector", c.input)
    de = etree.SubElement(root, _q("ssd", "DefaultExperiment"))
    de.set("startTime", _real(exp.start))
    de.set("stopTime", _real(exp.stop))
    ann = etree.SubElement(etree.SubElement(de, _q("ssd", "Annotations")), _q("ssc", "Annotation"))
    ann.set("type", "com.opensimulationplatform")
    alg = etree.SubElement(ann, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(alg, f"{{{OSP_NS}}}FixedStepAlgorithm").set("baseStepSize", _real(exp.step))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def build_ssp(scenario: Scenario, fmu_dir: str | Path | None = None, out: str | Path | None = None) -> Path:
    """Write ``<out>/<scenario slug>.ssp`` for the scenario's ``[ssp] run``; return its path.

    ``fmu_dir``: the FMU folder (default ``dist/``); a scenario naming a ``robot`` takes that
    robot's FMUs from ``<fmu_dir>/<robot>/``."""
    if scenario.kind != "closed_loop":
        raise ValueError(f"scenario {scenario.id} has no robot: no SSP")
    paths = fmu_paths(fmu_dir, scenario.robot)
    infos = {role: ModelInfo(role, paths[role]) for role in ROLES}
    run = scenario.ssp.get("run", scenario.runs[0].name)
    params = scenario.run_parameters(run)
    resolved = {role: infos[role].resolve(params.get(role, {})) for role in ROLES}
    # A parameter set for every component, empty when the scenario sets nothing of it: each
    # component then has its one binding (what validate_ssp checks).
    ssv_names = {role: f"resources/{role}.ssv" for role in ROLES}
    out_dir = Path(out) if out is not None else dist_dir()
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{scenario.slug}.ssp"
    tmp = target.with_suffix(".ssp.tmp")
    entries = [("SystemStructure.ssd", ssd_document(scenario, infos, ssv_names))]
    entries += [(name, ssv_document(role, infos[role], resolved[role])) for role, name in ssv_names.items()]
    entries += [(f"resources/{paths[role].name}", paths[role].read_bytes()) for role in ROLES]
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in entries:  # fixed time stamps: unchanged inputs give the same bytes
            info = zipfile.ZipInfo(name, date_time=(2024, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, data)
    tmp.replace(target)
    return target


def validate_ssp(path: str | Path) -> list[str]:
    """Validate an archive with pyssp-standard (XSD of the SSD and every SSV, connection
    semantics) and with the rules above. Returns warnings; raises on schema errors."""
    from pyssp_standard.ssd import SSD
    from pyssp_standard.ssv import SSV

    problems: list[str] = []
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="astsmc_ssp_") as tmp:
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            zf.extractall(tmp)
        ssd_path = Path(tmp) / "SystemStructure.ssd"
        ssd = SSD(ssd_path, mode="r")
        ssd.__check_compliance__()
        try:
            problems += ssd.check_connections(unconnected_inputs=True, connector_not_in_system=True)
        except Exception as exc:  # pyssp-standard fails on a connector it cannot find
            problems.append(f"pyssp-standard connection check failed: {exc!r}")
        for ssv_file in sorted(Path(tmp, "resources").glob("*.ssv")):
            SSV(ssv_file, mode="r").__check_compliance__()
        text = ssd_path.read_text(encoding="utf-8")
        tree = etree.parse(str(ssd_path))
    root = tree.getroot()
    if not text.lstrip().startswith("<?xml") or "<ssd:SystemStructureDescription" not in text:
        problems.append("root element is not written with the literal ssd: prefix")
    for c in root.iter(_q("ssd", "Connection")):
        if not c.get("startElement") or not c.get("endElement"):
            problems.append(f"connection without startElement/endElement: {dict(c.attrib)}")
    if list(root.iter(_q("ssc", "LinearTransformation"))) or list(root.iter(_q("ssd", "LinearTransformation"))):
        problems.append("LinearTransformation present")
    if root.find(_q("ssd", "DefaultExperiment")) is None:
        problems.append("no DefaultExperiment")
    for el in [root, *root.iter(_q("ssd", "System")), *root.iter(_q("ssd", "Component"))]:
        if not IDENT.match(el.get("name") or ""):
            problems.append(f"{etree.QName(el).localname} name {el.get('name')!r} is not an identifier")
    for comp in root.iter(_q("ssd", "Component")):
        if comp.get("source") not in names:
            problems.append(f"component {comp.get('name')}: source {comp.get('source')} not in the archive")
        binds = comp.findall(f"{_q('ssd', 'ParameterBindings')}/{_q('ssd', 'ParameterBinding')}")
        if len(binds) != 1:
            problems.append(f"component {comp.get('name')}: {len(binds)} parameter bindings (expected 1)")
        for b in binds:
            if b.get("source") not in names:
                problems.append(f"component {comp.get('name')}: parameter set {b.get('source')} not in the archive")
    return problems


def libcosim_ignored_parameters(path: str | Path) -> list[str]:
    """Parameters of the archive that libcosim will not apply although they change the run:
    libcosim drops every FMI 2.0 Enumeration variable of an FMU ("Enumeration variable type
    not supported ... will be ignored"), so a parameter set entry for one only logs a warning
    there. Entries equal to the FMU's start value are not listed (they change nothing)."""
    ignored = []
    with tempfile.TemporaryDirectory(prefix="astsmc_ssp_") as tmp:
        with zipfile.ZipFile(path) as zf:
            zf.extractall(tmp)
        root = etree.parse(str(Path(tmp, "SystemStructure.ssd"))).getroot()
        for comp in root.iter(_q("ssd", "Component")):
            info = ModelInfo(comp.get("name"), Path(tmp, comp.get("source")))
            for b in comp.iter(_q("ssd", "ParameterBinding")):
                pset = etree.parse(str(Path(tmp, b.get("source")))).getroot()
                for p in pset.iter(_q("ssv", "Parameter")):
                    v = info.variables.get(p.get("name"))
                    if v is None or v.type != "Enumeration":
                        continue
                    value = p[0].get("value")
                    if v.start is None or str(int(value)) != str(int(v.start)):  # a default changes nothing
                        ignored.append(f"{comp.get('name')}.{p.get('name')} = {value} (FMU default {v.start})")
    return ignored


def fmpy_parameter_set(ssp_path: str | Path):
    """The archive's per-component parameter sets merged into one fmpy ``ParameterSet``
    with ``Component.variable`` names, as ``fmpy.ssp.simulate_ssp(parameter_set=...)`` wants."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    ssd = read_ssd(str(ssp_path))
    merged = ParameterSet(name="merged")
    for comp in find_components(ssd.system):
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    merged.parameters.append(
                        Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=p.value, unit=p.unit)
                    )
    return merged


DEFAULT_SSP = "closed-loop"


def default_scenario(robot: str) -> Scenario:
    """The closed loop of a robot's three FMUs at their defaults, 10 s at 1 ms: what
    ``build-fmu.sh`` writes as ``dist/<Robot>/closed-loop.ssp`` for every robot it builds."""
    return scenario_from_dict(
        {
            "scenario": {
                "id": DEFAULT_SSP,
                "robot": robot,
                "title": f"{robot}: the closed loop at the FMUs' defaults",
                "description": (
                    "ASTSMC (the controller FMU's default law and gains) tracks the trajectory FMU's "
                    "default reference, a sinusoid about the middle of each joint's range; the plant at "
                    "its defaults (no disturbance, no noise). 10 s at 1 ms."
                ),
            },
            "experiment": {"start": 0.0, "stop": 10.0, "step": 1e-3},
        }
    )


def robot_scenarios(names: Iterable[str] | None = None, arms: bool = False) -> list[Scenario]:
    """The closed-loop scenarios (given by name, or every shipped one): by default those of the
    paper's 2-link FMUs in ``dist/``; ``arms=True`` also those naming a ``robot``."""
    if names:
        return [load_scenario(n) for n in names]
    return [s for s in list_scenarios() if s.kind == "closed_loop" and (arms or s.robot is None)]


def arm_scenarios() -> list[Scenario]:
    """The shipped scenarios that name a ``robot`` (the N-joint arms of ``dist/<Robot>/``)."""
    return [s for s in list_scenarios() if s.kind == "closed_loop" and s.robot is not None]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="astsmc_harness ssp", description="Write the SSP 1.0 archives of the robot scenarios."
    )
    ap.add_argument(
        "scenarios",
        nargs="*",
        help="scenario ids or files (default: every robot scenario, the N-joint arms' into <out>/<Robot>/)",
    )
    ap.add_argument(
        "--fmus", "--fmu-dir", dest="fmu_dir", default=None, help="folder with the three built FMUs (default: ./dist)"
    )
    ap.add_argument("--out", default=None, help="output folder (default: the FMU folder)")
    ap.add_argument("--dist", default=None, help="shorthand for --fmu-dir DIST --out DIST")
    ap.add_argument("--no-validate", action="store_true", help="skip the pyssp-standard validation")
    ap.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help=f"only the default closed loop of robot NAME, whose FMUs are in --fmu-dir: <out>/{DEFAULT_SSP}.ssp",
    )
    args = ap.parse_args(argv)
    if args.dist is not None:
        args.fmu_dir = args.fmu_dir or args.dist
        args.out = args.out or args.dist
    out = args.out if args.out is not None else args.fmu_dir
    status = 0
    if args.robot is not None:
        jobs = [(default_scenario(args.robot), out)]
    else:
        # beside its FMUs: dist/<Robot>/<scenario>.ssp
        jobs = [
            (sc, out if sc.robot is None else robot_dir(out or args.fmu_dir, sc.robot))
            for sc in robot_scenarios(args.scenarios, arms=True)
        ]
    for sc, where in jobs:
        path = build_ssp(sc, args.fmu_dir, where)
        msg = f"wrote {path}"
        ignored = libcosim_ignored_parameters(path)
        if ignored:
            print(
                f"warning: {path.name}: libcosim ignores FMI Enumeration variables; it will not apply "
                f"{', '.join(ignored)}",
                file=sys.stderr,
            )
        if not args.no_validate:
            problems = validate_ssp(path)
            if problems:
                status = 1
                msg += " -- INVALID: " + "; ".join(problems)
            else:
                msg += " (valid SSP 1.0: pyssp-standard)"
        print(msg)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
