"""Scenario files: data (TOML) naming the experiment, the FMU parameters and the runs.

A closed-loop scenario file has these tables (see ``astsmc_harness/scenarios/*.toml``):

``[scenario]``
    ``id`` (``"5.2"``), ``title``, ``figure``, ``description``, ``kind`` (``"closed_loop"``
    (default) or ``"surface"`` for 5.1), ``robot`` (``"Panda"``: the FMUs of
    ``dist/<robot>/``, with the plant ``<robot>Arm.fmu``; default: the paper's 2-link set in
    ``dist/``). The number of joints comes from the FMUs' model descriptions, so lists of
    per-joint values have one entry per joint of that robot.
``[experiment]``
    ``start``, ``stop``, ``step`` (s), ``master`` (``"gauss-seidel"`` or ``"jacobi"``),
    ``t_ss`` (start of the "steady state" window of the metrics, s).
``[parameters.<Component>]``
    FMU parameter values by variable name for ``Trajectory``, ``Controller``, ``Plant``. A
    list sets ``name[1]``, ``name[2]``, ...; a scalar given for an array name sets every
    element; enumerations take their item name (``controller = "ANFTSMC"``) or number;
    numbers may be arithmetic strings (``"pi/2"``).
``[[runs]]``
    ``name``, optional ``label`` and ``description``, ``set`` = ``{"Component.name" = value}``
    applied on top of the parameters.
``[[sweeps]]``
    ``name``, ``parameter`` (``"Controller.sigma"``), ``values``, ``runs`` (which runs to
    sweep), ``baseline`` (runs shown for comparison, not swept), ``metrics``.
``[ssp]``
    ``run``: the run written to this scenario's SSP archive.
``[[claims]]``
    The paper's claims and how they are checked (see :mod:`astsmc_harness.report.claims`).
``[[figures]]``
    Which plots the report draws (see :mod:`astsmc_harness.report.figures`).
``[connect]``
    ``"Component.fmu_name" = "name"`` (or ``[connect.Component]`` ``fmu_name = "name"``): the
    component's variable ``fmu_name`` is known to the harness as ``name``, so that an FMU
    naming its variables differently is connected by name (see :func:`parse_connect`).

Precedence of parameter values: ``[parameters]`` < the run's ``set`` < command-line ``--set``.
"""

from __future__ import annotations

import copy
import re
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ScenarioError
from .paths import FMU_FILES, SCENARIO_DIR, canonical_role
from .values import number

MASTERS = ("gauss-seidel", "jacobi")
#: A robot's name, as build-fmu.sh names its folder in dist/.
_ROBOT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

#: Parameters by component: ``{"Controller": {"sigma": 0.05, "theta": [0.1, 0.1]}, ...}``.
ParamSet = dict[str, dict[str, Any]]


@dataclass(frozen=True)
class Experiment:
    start: float = 0.0
    stop: float = 20.0
    step: float = 1e-3
    master: str = "gauss-seidel"
    t_ss: float = 10.0

    @property
    def n_steps(self) -> int:
        return int(round((self.stop - self.start) / self.step))

    def replace(self, **changes) -> Experiment:
        data = {k: getattr(self, k) for k in ("start", "stop", "step", "master", "t_ss")}
        data.update({k: v for k, v in changes.items() if v is not None})
        return make_experiment(data, "experiment")


@dataclass
class RunSpec:
    name: str
    label: str
    description: str = ""
    set: dict[str, Any] = field(default_factory=dict)


@dataclass
class SweepSpec:
    name: str
    parameter: str
    values: list
    runs: list[str]
    baseline: list[str] = field(default_factory=list)
    metrics: list[str] = field(default_factory=lambda: ["rms_e_ss", "tv_tau"])
    label: str = ""


@dataclass
class Scenario:
    id: str
    title: str
    path: Path | None
    kind: str = "closed_loop"
    figure: str = ""
    description: str = ""
    experiment: Experiment = field(default_factory=Experiment)
    parameters: ParamSet = field(default_factory=dict)
    runs: list[RunSpec] = field(default_factory=list)
    sweeps: list[SweepSpec] = field(default_factory=list)
    ssp: dict = field(default_factory=dict)
    claims: list[dict] = field(default_factory=list)
    figures: list[dict] = field(default_factory=list)
    surface: dict = field(default_factory=dict)
    #: ``[connect]``: role -> {the FMU's variable name: the name the harness connects it by}
    connect: dict[str, dict[str, str]] = field(default_factory=dict)
    #: ``[scenario] robot``: the FMUs of ``dist/<robot>/``; ``None``: the 2-link set in ``dist/``
    robot: str | None = None

    @property
    def slug(self) -> str:
        return self.path.stem if self.path is not None else self.id

    def run(self, name: str) -> RunSpec:
        for r in self.runs:
            if r.name.lower() == name.lower():
                return r
        raise ScenarioError(f"scenario {self.id}: no run named {name!r} (runs: {', '.join(r.name for r in self.runs)})")

    def run_parameters(self, run: str | RunSpec | None = None, overrides: Mapping[str, Any] | None = None) -> ParamSet:
        """The merged parameter set of one run: base < run's ``set`` < ``overrides``."""
        params = copy.deepcopy(self.parameters)
        if run is not None:
            spec = run if isinstance(run, RunSpec) else self.run(run)
            merge_overrides(params, spec.set, f"scenario {self.id} run {spec.name}")
        if overrides:
            merge_overrides(params, overrides, "override")
        return params


def split_key(key: str, what: str = "parameter") -> tuple[str, str]:
    """``"Controller.theta[1]"`` → ``("Controller", "theta[1]")``."""
    if "." not in key:
        raise ScenarioError(f"{what} {key!r}: expected Component.name (e.g. Controller.sigma)")
    comp, name = key.split(".", 1)
    try:
        role = canonical_role(comp)
    except KeyError as exc:
        raise ScenarioError(f"{what} {key!r}: {exc.args[0]}") from None
    if not name:
        raise ScenarioError(f"{what} {key!r}: empty variable name")
    return role, name


def component_items(table: Mapping[str, Any], what: str) -> Iterator[tuple[str, str, Any, str]]:
    """``(role, name, value, key)`` of each entry of ``{"Component.name": value}`` or of nested
    ``{"Component": {name: value}}``; ``key`` is the entry's key (``Component.name`` when nested)."""
    for key, value in table.items():
        if isinstance(value, Mapping):
            try:
                role = canonical_role(key)
            except KeyError as exc:
                raise ScenarioError(f"{what}: {exc.args[0]}") from None
            for name, v in value.items():
                yield role, name, v, f"{role}.{name}"
            continue
        role, name = split_key(key, what)
        yield role, name, value, key


def merge_overrides(params: ParamSet, overrides: Mapping[str, Any], what: str) -> ParamSet:
    """Apply ``{"Component.name": value}`` (or nested ``{"Component": {name: value}}``)."""
    for role, name, value, _ in component_items(overrides, what):
        params.setdefault(role, {})[name] = value
    return params


def parse_connect(table: Mapping[str, Any], what: str = "connect") -> dict[str, dict[str, str]]:
    """``{"Plant.theta[1]": "q[1]"}`` (or ``{"Plant": {"theta[1]": "q[1]"}}``) -> ``{"Plant":
    {"theta[1]": "q[1]"}}``: the Plant's variable ``theta[1]`` is known to the harness as
    ``q[1]``, so the connections by name feed it to ``Controller.q[1]``. The new name may repeat
    the component (``"Plant.q[1]"``); it is a rename within one component, never across."""
    out: dict[str, dict[str, str]] = {}

    def add(role: str, old: str, new: Any, key: str) -> None:
        if not isinstance(new, str) or not new.strip():
            raise ScenarioError(f"{what} {key}: expected the new variable name as text, got {new!r}")
        new = new.strip()
        if "." in new:
            try:
                other = canonical_role(new.split(".", 1)[0])
            except KeyError:
                other = None  # a dotted variable name
            if other is not None and other != role:
                raise ScenarioError(
                    f"{what} {key} = {new!r}: a mapping renames a variable of {role}; "
                    f"it cannot name a variable of {other}"
                )
            if other == role:
                new = new.split(".", 1)[1]
        if old in out.setdefault(role, {}):
            raise ScenarioError(f"{what}: {role}.{old} is mapped twice")
        out[role][old] = new

    for role, name, new, key in component_items(table, what):
        add(role, name, new, key)
    return out


def make_experiment(data: Mapping[str, Any], where: str) -> Experiment:
    unknown = set(data) - {"start", "stop", "step", "master", "t_ss"}
    if unknown:
        raise ScenarioError(f"{where}: unknown keys {sorted(unknown)}")
    start = number(data.get("start", 0.0), f"{where}.start")
    stop = number(data.get("stop", 20.0), f"{where}.stop")
    step = number(data.get("step", 1e-3), f"{where}.step")
    master = str(data.get("master", "gauss-seidel")).lower().replace("_", "-")
    if master in ("gs", "gaussseidel"):
        master = "gauss-seidel"
    t_ss = number(data.get("t_ss", 10.0), f"{where}.t_ss")
    if not step > 0:
        raise ScenarioError(f"{where}: step must be > 0 (got {step})")
    if not stop > start:
        raise ScenarioError(f"{where}: stop ({stop}) must be after start ({start})")
    n = (stop - start) / step
    if abs(n - round(n)) > 1e-6 * max(1.0, n):
        raise ScenarioError(f"{where}: (stop - start) / step = {n} is not a whole number of steps")
    if master not in MASTERS:
        raise ScenarioError(f"{where}: master must be one of {MASTERS} (got {master!r})")
    return Experiment(start=start, stop=stop, step=step, master=master, t_ss=t_ss)


_TOP_KEYS = {
    "scenario",
    "experiment",
    "parameters",
    "runs",
    "sweeps",
    "ssp",
    "claims",
    "figures",
    "surface",
    "fast_terminal",
    "connect",
}


def read_toml(path: Path, error: type[Exception]) -> dict[str, Any]:
    """The TOML file ``path``, read; ``error`` naming the file when it is not valid TOML."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: invalid TOML: {exc}") from None


def load_scenario(source: str | Path) -> Scenario:
    """Load a scenario by file path, by id (``"5.2"``) or by file stem (``"5.2-robustness"``)."""
    path = resolve_scenario_path(source)
    data = read_toml(path, ScenarioError)
    return scenario_from_dict(data, path)


def scenario_from_dict(data: Mapping[str, Any], path: Path | None = None) -> Scenario:
    where = str(path) if path else "scenario"
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise ScenarioError(f"{where}: unknown top-level tables {sorted(unknown)}")
    head = data.get("scenario", {})
    if "id" not in head:
        raise ScenarioError(f"{where}: [scenario] needs an id")
    kind = head.get("kind", "closed_loop")
    if kind not in ("closed_loop", "surface"):
        raise ScenarioError(f"{where}: [scenario] kind must be closed_loop or surface")
    robot = head.get("robot")
    if robot is not None and (not isinstance(robot, str) or not _ROBOT_NAME.match(robot)):
        raise ScenarioError(
            f"{where}: [scenario] robot must name a folder of dist/ "
            f"(a letter, then letters, digits or _), got {robot!r}"
        )
    if robot is not None and kind != "closed_loop":
        raise ScenarioError(f"{where}: [scenario] robot is for closed-loop scenarios only")
    sc = Scenario(
        id=str(head["id"]),
        title=head.get("title", ""),
        path=path,
        kind=kind,
        figure=head.get("figure", ""),
        description=head.get("description", "").strip(),
        robot=robot,
    )
    if kind == "surface":
        sc.surface = dict(data.get("surface", {}))
        sc.surface.update({k: v for k, v in data.get("fast_terminal", {}).items()})
        sc.claims = list(data.get("claims", []))
        sc.figures = list(data.get("figures", []))
        return sc

    sc.experiment = make_experiment(data.get("experiment", {}), f"{where} [experiment]")
    params: ParamSet = {}
    for comp, values in data.get("parameters", {}).items():
        try:
            role = canonical_role(comp)
        except KeyError as exc:
            raise ScenarioError(f"{where} [parameters.{comp}]: {exc.args[0]}") from None
        if not isinstance(values, Mapping):
            raise ScenarioError(f"{where} [parameters.{comp}] must be a table")
        params.setdefault(role, {}).update(values)
    sc.parameters = params
    sc.connect = parse_connect(data.get("connect", {}), f"{where} [connect]")

    names = set()
    for i, r in enumerate(data.get("runs", [])):
        if "name" not in r:
            raise ScenarioError(f"{where}: run #{i + 1} needs a name")
        unknown = set(r) - {"name", "label", "description", "set"}
        if unknown:
            raise ScenarioError(f"{where}: run {r['name']}: unknown keys {sorted(unknown)}")
        if r["name"].lower() in names:
            raise ScenarioError(f"{where}: duplicate run name {r['name']!r}")
        names.add(r["name"].lower())
        settings = dict(r.get("set", {}))
        merge_overrides({}, settings, f"{where} run {r['name']}")  # validates the keys
        sc.runs.append(RunSpec(r["name"], r.get("label", r["name"]), r.get("description", ""), settings))
    if not sc.runs:
        sc.runs.append(RunSpec("default", "default"))

    for s in data.get("sweeps", []):
        for key in ("name", "parameter", "values", "runs"):
            if key not in s:
                raise ScenarioError(f"{where}: sweep needs {key!r}")
        split_key(s["parameter"], f"{where} sweep {s['name']}")
        for rn in list(s["runs"]) + list(s.get("baseline", [])):
            sc.run(rn)
        sc.sweeps.append(
            SweepSpec(
                name=s["name"],
                parameter=s["parameter"],
                values=list(s["values"]),
                runs=list(s["runs"]),
                baseline=list(s.get("baseline", [])),
                metrics=list(s.get("metrics", ["rms_e_ss", "tv_tau"])),
                label=s.get("label", s["parameter"]),
            )
        )
    sc.ssp = dict(data.get("ssp", {}))
    if "run" in sc.ssp:
        sc.run(sc.ssp["run"])
    sc.claims = list(data.get("claims", []))
    sc.figures = list(data.get("figures", []))
    return sc


def resolve_scenario_path(source: str | Path) -> Path:
    p = Path(source)
    if p.suffix == ".toml" and p.is_file():
        return p.resolve()
    text = str(source)
    candidates = sorted(SCENARIO_DIR.glob("*.toml"))
    for c in candidates:
        if c.stem == text or c.stem.split("-", 1)[0] == text:
            return c
    raise ScenarioError(
        f"no scenario {text!r}; known: {', '.join(c.stem for c in candidates) or '(none)'} (or give a .toml path)"
    )


def list_scenarios() -> list[Scenario]:
    """Every scenario shipped in ``astsmc_harness/scenarios/``, in file-name order (5.1, 5.2, ...)."""
    return [load_scenario(p) for p in sorted(SCENARIO_DIR.glob("*.toml"))]


__all__ = [
    "Experiment",
    "RunSpec",
    "SweepSpec",
    "Scenario",
    "ParamSet",
    "FMU_FILES",
    "load_scenario",
    "list_scenarios",
    "merge_overrides",
    "split_key",
    "resolve_scenario_path",
    "parse_connect",
]
