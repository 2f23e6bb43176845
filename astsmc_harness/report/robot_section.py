"""The report's section "Beyond the paper: 6- and 7-joint arms" (``astsmc paper``).

The scenarios that name a ``robot`` (``astsmc_harness/scenarios/beyond-*.toml``) run the five
laws on the robot FMUs of ``dist/<Robot>/``. This module turns their outcomes into the
section: a summary over robots and laws, the per-joint metrics tables in the form of Section 5,
the per-joint figures, the SSP cross-check of each robot's archive, and findings written from
the measured numbers by :func:`findings` (every number in a sentence is read from the metrics;
a statement is made only when the numbers say it, with the criterion in the sentence).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..core.formatting import fmt, markdown_table
from .sections import claims_lines, crosscheck_table, figure_lines, runs_lines, scenario_head

if TYPE_CHECKING:
    from .outcomes import ScenarioOutcome

SECTION_TITLE = "Beyond the paper: 6- and 7-joint arms"

#: Robot names as the section writes them (the scenario's ``robot`` otherwise).
ROBOT_NAMES = {"Puma560": "PUMA 560", "Panda": "Franka Emika Panda", "UR5": "UR5"}


def robot_name(robot: str | None) -> str:
    return ROBOT_NAMES.get(robot or "", robot or "2-link arm")


def n_joints(o: ScenarioOutcome) -> int:
    first = next(iter(o.runs.values()))
    return len(first["metrics"]["joints"])


def limits(entry: Mapping[str, Any]) -> list[float] | None:
    """The upper torque limit of each joint (N·m) a run used, from its parameters."""
    res = entry.get("result")
    if res is None:
        return None
    p = res.meta.get("parameters", {}).get("Controller", {})
    n = res.meta.get("n_joints") or 0
    hi = [p.get(f"tau_max[{j}]") for j in range(1, n + 1)]
    lo = [p.get(f"tau_min[{j}]") for j in range(1, n + 1)]
    if any(x is None for x in hi + lo):
        return None
    return [min(abs(a), abs(b)) for a, b in zip(lo, hi, strict=True)]


def run_summary(entry: Mapping[str, Any]) -> dict[str, Any]:
    """Per run, over the joints: the worst steady-state RMS and max error (with the joint),
    the summed torque variation, the longest time in saturation, the peak torque as a share of
    the joint's limit, and the wall times."""
    joints = entry["metrics"]["joints"]

    def worst(key: str) -> tuple[float, int]:
        vals = [(j[key], i + 1) for i, j in enumerate(joints) if j[key] is not None and not math.isnan(j[key])]
        return max(vals) if vals else (math.nan, 0)

    out: dict[str, Any] = {"label": entry["label"]}
    out["rms_e_ss"], out["rms_e_ss_joint"] = worst("rms_e_ss")
    out["max_abs_e_ss"], out["max_abs_e_ss_joint"] = worst("max_abs_e_ss")
    out["tv_tau"] = float(sum(j["tv_tau"] for j in joints))
    out["sat_time"], out["sat_joint"] = worst("sat_time")
    lim = limits(entry)
    if lim is not None:
        shares = [(j["peak_tau"] / li, i + 1) for i, (j, li) in enumerate(zip(joints, lim, strict=True)) if li > 0]
        out["peak_share"], out["peak_share_joint"] = max(shares) if shares else (math.nan, 0)
    else:
        out["peak_share"], out["peak_share_joint"] = math.nan, 0
    out["wall_time_s"] = entry.get("wall_time_s")
    step = entry.get("step_wall_s") or {}
    out["plant_wall_s"] = step.get("Plant")
    m = entry["metrics"]
    for key in ("ee_rms_mm", "ee_rms_ss_mm", "ee_max_ss_mm", "rot_rms_ss_deg", "sat_share", "recovery_s"):
        out[key] = m.get(key)
    out["limit_contacts"] = m.get("limit_contacts", 0)
    out["stops"] = sorted(m.get("stops") or [], key=lambda x: x["first_time"])
    return out


def at_stop(s: Mapping[str, Any]) -> bool:
    """Did the run meet a joint stop (a joint beyond a limit, or a contact counted)?"""
    return bool(s.get("stops")) or bool(s.get("limit_contacts"))


def stop_text(s: Mapping[str, Any], most: int = 2) -> str:
    """Which joints met a stop and when, first ones first: ``joint 6 (upper) at 0.84 s``."""
    stops = s.get("stops") or []
    parts = [f"joint {x['joint']} ({x['side']}) at {x['first_time']:.2f} s" for x in stops[:most]]
    if len(stops) > most:
        parts.append(f"{len(stops) - most} more")
    contacts = s.get("limit_contacts") or 0
    text = ", ".join(parts) if parts else "a joint"
    return f"{text}; {contacts} contact{'s' if contacts != 1 else ''}"


def _mm(x: Any) -> str:
    return "—" if x is None else fmt(x)


def _share(x: Any) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f} %"


def _recovery(x: Any) -> str:
    if x is None:
        return "—"
    return "never" if math.isinf(x) else fmt(x)


def summary_rows(outcomes: Sequence[ScenarioOutcome]) -> tuple[list[str], list[list[str]]]:
    header = [
        "scenario",
        "law",
        "worst RMS e (t≥t_ss) [rad] (joint)",
        "worst max|e| (t≥t_ss) [rad] (joint)",
        "tool: RMS ‖e_p‖ (t≥t_ss) [mm]",
        "tool: max ‖e_p‖ (t≥t_ss) [mm]",
        "tool: RMS e_R (t≥t_ss) [deg]",
        "ΣTV(τ) over the joints [N·m]",
        "share of the run saturated",
        "longest t_sat [s] (joint)",
        "largest peak|τ| / limit (joint)",
        "wall [s]",
        "plant doStep [s]",
    ]
    rows = []
    for o in outcomes:
        for entry in o.runs.values():
            s = run_summary(entry)
            share = "—" if math.isnan(s["peak_share"]) else f"{100 * s['peak_share']:.0f} % ({s['peak_share_joint']})"
            if at_stop(s):  # tens of radians of "error" would only say the joint went round its stop
                joint_err = [f"at a stop: {stop_text(s)}", "(at a stop)"]
            else:
                joint_err = [
                    f"{fmt(s['rms_e_ss'])} ({s['rms_e_ss_joint']})",
                    f"{fmt(s['max_abs_e_ss'])} ({s['max_abs_e_ss_joint']})",
                ]
            rows.append(
                [
                    f"`{o.scenario.id}`",
                    s["label"],
                    *joint_err,
                    _mm(s["ee_rms_ss_mm"]),
                    _mm(s["ee_max_ss_mm"]),
                    _mm(s["rot_rms_ss_deg"]),
                    fmt(s["tv_tau"]),
                    _share(s["sat_share"]),
                    f"{fmt(s['sat_time'])} ({s['sat_joint']})" if s["sat_time"] else "0",
                    share,
                    fmt(s["wall_time_s"]),
                    fmt(s["plant_wall_s"]),
                ]
            )
    return header, rows


#: A run tuned by a study is named after the run it tunes with this suffix (``ANSMC_tuned``).
TUNED_SUFFIX = "_tuned"


def gain_rows(o: ScenarioOutcome) -> tuple[list[str], list[list[str]]]:
    """The gains of each tuned run beside the robot FMU's defaults (the default run's): one
    row per gain the run sets (one value for every joint, or one per joint)."""
    header = ["law", "gain", "default (the robot FMU's)", "tuned", "tuned / default"]
    rows = []
    for spec in o.scenario.runs:
        if not spec.name.endswith(TUNED_SUFFIX) or spec.name not in o.runs:
            continue
        for key, value in spec.set.items():
            role, _, name = key.partition(".")
            if role != "Controller" or name == "controller":
                continue
            default = o.gain_defaults.get(name, o.gain_defaults.get(f"{name}[1]"))
            tuned = value if not isinstance(value, list) else "/".join(fmt(float(v)) for v in value)
            ratio = (
                fmt(float(value) / default)
                if default and not isinstance(value, list) and isinstance(value, (int, float))
                else "—"
            )
            rows.append([o.runs[spec.name]["label"], f"`{name}`", fmt(default), fmt(tuned), ratio])
    return header, rows


def task_rows(o: ScenarioOutcome) -> tuple[list[str], list[list[str]]]:
    """One scenario's runs in task space: the tool's errors, the saturation and the stops."""
    header = [
        "run",
        "RMS ‖e_p‖ [mm]",
        "RMS ‖e_p‖ (t≥t_ss) [mm]",
        "max ‖e_p‖ (t≥t_ss) [mm]",
        "RMS e_R (t≥t_ss) [deg]",
        "max e_R (t≥t_ss) [deg]",
        "share saturated",
        "episodes",
        "RMS ‖e_p‖ saturated / not [mm]",
        "recovery to 1 mm [s]",
        "ΣTV(τ) [N·m]",
        "joint stops",
    ]
    rows = []
    for entry in o.runs.values():
        m, s = entry["metrics"], run_summary(entry)
        rows.append(
            [
                entry["label"],
                _mm(m.get("ee_rms_mm")),
                _mm(m.get("ee_rms_ss_mm")),
                _mm(m.get("ee_max_ss_mm")),
                _mm(m.get("rot_rms_ss_deg")),
                _mm(m.get("rot_max_ss_deg")),
                _share(m.get("sat_share")),
                _mm(m.get("sat_episodes")),
                f"{_mm(m.get('ee_rms_sat_mm'))} / {_mm(m.get('ee_rms_unsat_mm'))}",
                _recovery(m.get("recovery_s")),
                _mm(m.get("tv_tau_total")),
                stop_text(s) if at_stop(s) else "none",
            ]
        )
    return header, rows


def _plant_wall(entry: Mapping[str, Any]) -> float:
    return float((entry.get("step_wall_s") or {}).get("Plant", math.nan))


def _names(labels: Sequence[str]) -> str:
    labels = list(labels)
    if len(labels) <= 1:
        return "".join(labels)
    return ", ".join(labels[:-1]) + " and " + labels[-1]


def _ratio(a: float, b: float) -> str:
    r = a / b if b else math.inf
    return f"{r:.0f}×" if r >= 10 else f"{r:.1f}×"


def findings(o: ScenarioOutcome, ref_amplitude: float | None = None) -> list[str]:
    """Sentences on one robot's outcome, each computed from its metrics.

    Runs that repeat an earlier run bit for bit (``o.identical``) are named with it
    (``ASTSMC (= ASTSMCSC)``) rather than ranked twice. ``ref_amplitude``: the smallest
    amplitude of the reference over the joints (rad); a law whose steady-state max error
    exceeds it is said not to follow the reference (the criterion is in the sentence)."""
    runs = {n: run_summary(r) for n, r in o.runs.items()}
    metrics = {n: r["metrics"] for n, r in o.runs.items()}
    label = {n: r["label"] for n, r in o.runs.items()}
    for n, same in o.identical.items():  # "ASTSMC (= ASTSMCSC)"
        label[same] = label[same] + f" (= {o.runs[n]['label']})"
    distinct = [n for n in runs if n not in o.identical]
    nj = n_joints(o)
    exp = next(iter(o.runs.values()))["result"]
    span = (exp.meta["stop"] - exp.meta["start"]) if exp is not None else None
    t_ss = next(iter(metrics.values()))["t_ss"]
    out: list[str] = []

    stopped = [n for n in distinct if at_stop(runs[n])]
    if stopped:
        parts = [f"{label[n]} ({stop_text(runs[n])})" for n in stopped]
        out.append(
            f"**Joint stops.** {_names(parts)}: the arm was driven into its stops (first contacts listed), so "
            "its joint errors measure how far the joints were thrown, not tracking; they are left out of the "
            "rankings below."
        )
    distinct = [n for n in distinct if n not in stopped]
    if not distinct:
        return out
    lost = []
    if ref_amplitude is not None:
        lost = [n for n in distinct if runs[n]["max_abs_e_ss"] > ref_amplitude]

    tool = [n for n in distinct if runs[n].get("ee_rms_ss_mm") is not None]
    if tool:
        by_tool = sorted(tool, key=lambda n: runs[n]["ee_rms_ss_mm"])
        order = "; ".join(
            f"{label[n]} {fmt(runs[n]['ee_rms_ss_mm'])} mm (max {fmt(runs[n]['ee_max_ss_mm'])} mm, "
            f"orientation {fmt(runs[n]['rot_rms_ss_deg'])} deg)"
            for n in by_tool
        )
        out.append(f"**At the tool.** RMS position error of the tool for t ≥ {t_ss:g} s, from best to worst: {order}.")

    # accuracy: rank by the worst joint's steady-state RMS error
    ranked = sorted(distinct, key=lambda n: runs[n]["rms_e_ss"])
    if ranked:
        best = ranked[0]
        # joints on which it is the best of every law
        wins = sum(
            1
            for j in range(nj)
            if all(metrics[best]["joints"][j]["rms_e_ss"] <= m["joints"][j]["rms_e_ss"] for m in metrics.values())
        )
        order = "; ".join(
            f"{label[n]} {fmt(runs[n]['rms_e_ss'])} rad (joint {runs[n]['rms_e_ss_joint']})" for n in ranked
        )
        text = (
            f"**Accuracy.** Worst joint's RMS error for t ≥ {t_ss:g} s, from best to worst: {order}. "
            f"{label[best]} has the lowest steady-state RMS error of all laws on {wins} of {nj} joints"
        )
        if len(ranked) > 1:
            second = ranked[1]
            factor = _ratio(runs[second]["rms_e_ss"], runs[best]["rms_e_ss"])
            text += f"; its worst joint's is {factor} smaller than the next law's ({label[second]})"
        out.append(text + ".")
    if lost:
        parts = []
        for n in lost:
            s = runs[n]
            sat = (
                f"; torque at a limit for {fmt(s['sat_time'])} s of the {span:g} s on joint {s['sat_joint']}"
                if s["sat_time"] and span
                else ""
            )
            parts.append(f"{label[n]} (max |e| {fmt(s['max_abs_e_ss'])} rad on joint {s['max_abs_e_ss_joint']}{sat})")
        out.append(
            f"**Lost tracking.** {_names(parts)}: for t ≥ {t_ss:g} s the error exceeds the reference's "
            f"{fmt(ref_amplitude)} rad amplitude, so the arm does not follow the reference with these gains."
        )

    # smoothness: rank by the summed total variation of τ (of the runs clear of the stops)
    smooth = sorted(distinct, key=lambda n: runs[n]["tv_tau"])
    ref = smooth[0]
    order = "; ".join(
        f"{label[n]} {fmt(runs[n]['tv_tau'])} N·m"
        + ("" if n == ref else f" ({_ratio(runs[n]['tv_tau'], runs[ref]['tv_tau'])})")
        for n in smooth
    )
    out.append(f"**Smoothness.** ΣTV(τ) over the joints, from smoothest: {order}.")

    # saturation, and what the compensation of ASTSMCSC does with it
    every = [n for n in runs if n not in o.identical]
    never = [n for n in every if not runs[n]["sat_time"]]
    hit = [n for n in every if runs[n]["sat_time"]]
    parts = []
    if never:
        shares = [
            f"{label[n]} {100 * runs[n]['peak_share']:.0f} % (joint {runs[n]['peak_share_joint']})"
            for n in never
            if not math.isnan(runs[n]["peak_share"])
        ]
        verb = "commands" if len(never) == 1 else "command"
        text = f"{_names([label[n] for n in never])} never {verb} a torque beyond the limits"
        if shares:
            text += f" (largest peak |τ| as a share of the joint's limit: {', '.join(shares)})"
        parts.append(text)
    if hit:
        longest = ", ".join(
            f"{label[n]} {fmt(runs[n]['sat_time'])} s on joint {runs[n]['sat_joint']}"
            + (f", {_share(runs[n]['sat_share'])} of the run with some joint saturated" if runs[n]["sat_share"] else "")
            for n in hit
        )
        verb = "commands" if len(hit) == 1 else "command"
        parts.append(
            f"{_names([label[n] for n in hit])} {verb} torques beyond the limits (longest over the joints: {longest})"
        )
    out.append("**Saturation.** " + "; ".join(parts) + ".")
    if "ASTSMCSC" in runs and "ASTSMC" in runs:
        a, b = "ASTSMCSC", "ASTSMC"
        la, lb = o.runs[a]["label"], o.runs[b]["label"]
        if o.identical.get(a) == b and not runs[b]["sat_time"]:
            out.append(
                f"**{la} against {lb}.** {la}'s run is identical to {lb}'s, bit for bit: {lb} never saturates "
                "here, so the compensation (29)-(30) never acts. Whether it helps under saturation (Section 5.4's "
                "question) is not posed by this scenario."
            )
        elif o.identical.get(a) == b:
            out.append(f"**{la} against {lb}.** {la}'s run is identical to {lb}'s, bit for bit.")
        else:
            from ..core.metrics import LABELS

            keys = ("rms_e", "rms_e_ss", "iae", "itae")
            counts = {
                k: sum(1 for ja, jb in zip(metrics[a]["joints"], metrics[b]["joints"], strict=True) if ja[k] < jb[k])
                for k in keys
            }
            text = ", ".join(f"{LABELS[k][0]} on {c} of {nj} joints" for k, c in counts.items())
            ra, rb = runs[a], runs[b]
            sat = (
                f"With {lb} beyond a limit up to {fmt(rb['sat_time'])} s (joint {rb['sat_joint']}"
                + (f"; some joint saturated {_share(rb['sat_share'])} of the run" if rb["sat_share"] else "")
                + ")"
                if rb["sat_time"]
                else f"With {lb} never beyond a limit"
            )
            if at_stop(rb) and not at_stop(ra):
                note = (
                    f", and its tool stays within {fmt(ra['ee_max_ss_mm'])} mm of the reference for t ≥ {t_ss:g} s"
                    if ra.get("ee_max_ss_mm") is not None
                    else ""
                )
                out.append(
                    f"**{la} against {lb}.** {sat}, {lb} is driven into the joint stops ({stop_text(rb)}); "
                    f"{la} (saturated {_share(ra['sat_share'])} of the run) never meets a stop{note}."
                )
            elif at_stop(rb) and at_stop(ra):
                out.append(f"**{la} against {lb}.** {sat}; both are driven into the joint stops.")
            else:
                note = ""
                if ra.get("ee_rms_mm") is not None and rb.get("ee_rms_mm") is not None:
                    note = (
                        f" At the tool: RMS position error {fmt(ra['ee_rms_mm'])} against {fmt(rb['ee_rms_mm'])} mm "
                        f"over the run, {fmt(ra['ee_rms_ss_mm'])} against {fmt(rb['ee_rms_ss_mm'])} mm for "
                        f"t ≥ {t_ss:g} s; recovery to 1 mm after saturation {_recovery(ra['recovery_s'])} against "
                        f"{_recovery(rb['recovery_s'])} s; ΣTV(τ) {fmt(ra['tv_tau'])} against {fmt(rb['tv_tau'])} N·m."
                    )
                out.append(f"**{la} against {lb}.** {sat}, {la}'s error is lower than {lb}'s in {text}.{note}")
    return out


def across(outcomes: Sequence[ScenarioOutcome], amplitudes: Mapping[str, float] | None = None) -> list[str]:
    """One sentence per law over the robots: its worst joint's steady-state RMS error and its
    rank on each robot, whether it followed the reference, and its saturation."""
    laws: dict[str, str] = {}
    for o in outcomes:
        for n, r in o.runs.items():
            laws.setdefault(n, r["label"])
    out = []
    for law, lab in laws.items():
        parts = []
        for o in outcomes:
            if law not in o.runs:
                continue
            runs = {n: run_summary(r) for n, r in o.runs.items() if n not in o.identical}
            key = o.identical.get(law, law)
            ranked = sorted(runs, key=lambda n: runs[n]["rms_e_ss"])
            s = runs[key]
            amp = (amplitudes or {}).get(o.scenario.id)
            sat = f"; beyond a limit up to {fmt(s['sat_time'])} s" if s["sat_time"] else "; never beyond a limit"
            if s.get("sat_share"):
                sat += f" ({_share(s['sat_share'])} of the run)"
            if at_stop(s):
                parts.append(f"`{o.scenario.id}` at the joint stops ({stop_text(s, 1)}{sat})")
                continue
            clear = [n for n in ranked if not at_stop(runs[n])]
            lost = "; does not follow the reference" if amp is not None and s["max_abs_e_ss"] > amp else ""
            tool = f", tool {fmt(s['ee_rms_ss_mm'])} mm" if s.get("ee_rms_ss_mm") is not None else ""
            parts.append(
                f"`{o.scenario.id}` {fmt(s['rms_e_ss'])} rad{tool} "
                f"(rank {clear.index(key) + 1} of {len(clear)} clear of the stops{lost}{sat})"
            )
        twins = {o.runs[o.identical[law]]["label"] for o in outcomes if law in o.identical}
        note = ""
        if len(twins) == 1 and all(law in o.identical for o in outcomes if law in o.runs):
            note = f" Identical to {twins.pop()} on every robot, bit for bit."
        out.append(f"**{lab}**: " + "; ".join(parts) + "." + note)
    return out


def _claim_runs(spec: Mapping[str, Any]) -> list[str]:
    """The runs a claim's check reads (``a``, ``b``, ``best``, ``among``, ``runs``), in order."""
    out: list[str] = []
    for key in ("a", "b", "best", "among", "runs"):
        v = spec.get(key)
        for r in [v] if isinstance(v, str) else list(v or []):
            if r not in out:
                out.append(r)
    return out


def question_lines(outcomes: Sequence[ScenarioOutcome]) -> list[str]:
    """The paper's claims posed on each arm: a matrix of the verdicts (claim x arm), then one
    row per claim and arm with its numbers and the runs that met a joint stop (the scenarios
    with claims: the saturation scenarios); nothing when no scenario has any."""
    from .sections import VERDICT_MARK

    posed = [o for o in outcomes if o.claims]
    if not posed:
        return []
    out = [
        "### The paper's saturation question on the real arms",
        "",
        "The paper's contribution is ASTSMCSC, ASTSMC with the saturation compensation (29)-(30); Section 5.4 asks "
        "whether it tracks better than ASTSMC when the torque limits act. Posed on each arm by its saturation "
        "scenario (a payload near the rated one, a fast motion inside the joint ranges, the description's torque "
        "limits in the controller and in the drives; below), at the tool in mm and degrees, with the robot FMUs' "
        "default gains (Table 1 on every joint) and with every law's gains tuned with the same budget "
        '(runs "(tuned)"; docs/tuning.md, "The saturation scenarios"). Verdicts are computed from the runs, '
        "as in Section 5; a run that met a joint stop is named as such (its errors then measure how far the arm "
        "was thrown, not tracking).",
        "",
    ]
    arms = [robot_name(o.scenario.robot) for o in posed]
    generic: dict[str, str] = {}  # claim id without the arm's prefix -> its text (the first arm's)
    verdict: dict[tuple[str, str], str] = {}
    for o, arm in zip(posed, arms, strict=True):
        for c in o.claims:
            key = c.id.split("-", 1)[1] if "-" in c.id else c.id
            src = "" if c.source == "paper" else f" *({c.source})*"
            generic.setdefault(key, f"{c.text}{src}")
            verdict[(key, arm)] = VERDICT_MARK.get(c.verdict, c.verdict)
    rows = [[text] + [verdict.get((key, arm), "—") for arm in arms] for key, text in generic.items()]
    out += [markdown_table(["claim", *arms], rows), ""]
    out += [
        "The numbers behind each verdict (‖e_p‖ in mm, e_R in deg, recovery in s, ΣTV(τ) in N·m):",
        "",
    ]
    rows = []
    for o, arm in zip(posed, arms, strict=True):
        specs = {c["id"]: c for c in o.scenario.claims}
        for c in o.claims:
            runs = [r for r in _claim_runs(specs.get(c.id, {})) if r in o.runs]
            stopped = [r for r in runs if at_stop(run_summary(o.runs[r]))]
            stops = "; ".join(f"{o.runs[r]['label']}: {stop_text(run_summary(o.runs[r]), 1)}" for r in stopped)
            evidence = "; ".join(c.evidence)
            rows.append([arm, c.id, VERDICT_MARK.get(c.verdict, c.verdict), evidence, stops or "none"])
    out += [markdown_table(["arm", "claim", "verdict", "the numbers", "runs at a joint stop"], rows), ""]
    return out


def robot_section_lines(
    outcomes: Sequence[ScenarioOutcome],
    out_dir: Path,
    wall: float,
    n_runs: int,
    checks: Sequence[dict] | None = None,
    amplitudes: Mapping[str, float] | None = None,
    stop: float | None = None,
) -> list[str]:
    """The section's lines (Markdown)."""
    outcomes = sorted(outcomes, key=n_joints)
    lines: list[str] = [f"## {SECTION_TITLE}", ""]
    add = lines.append
    # One name per arm: an arm has several scenarios (its saturation scenario beside the other).
    arms = dict.fromkeys(f"{robot_name(o.scenario.robot)} ({n_joints(o)} joints)" for o in outcomes)
    robots = _names(list(arms))
    add(
        f"The five laws on {robots}, with the robot FMUs of `dist/<Robot>/` (`<Robot>Arm.fmu`, "
        "`SlidingModeController.fmu`, `JointTrajectory.fmu`, each carrying the robot's description;"
    )
    add(
        "docs/robots.md). The closed loop, the master, the step and the metrics are those of Section 5, for N joints. "
        f"{n_runs} closed-loop runs in {wall:.1f} s wall time"
        + (f"; **shortened runs: stop time {stop:g} s**." if stop else ".")
        + " Scenario files: "
        + ", ".join(f"`{o.scenario.slug}.toml`" for o in outcomes)
        + "."
    )
    add("")
    lines += question_lines(outcomes)
    add("### Summary over the robots and laws")
    add("")
    add(markdown_table(*summary_rows(outcomes)))
    add("")
    add(
        '"worst" and "longest" are over the joints (the joint in brackets); the limit is the joint\'s torque '
        "limit; \"plant doStep\" is the wall time spent in the plant FMU's `fmi2DoStep`, of the run's wall time."
    )
    add("")
    add(
        "Across the robots (worst joint's RMS error for t ≥ t_ss, its rank among the distinct runs on that robot; "
        '"does not follow the reference": the steady-state max |e| exceeds the reference\'s amplitude):'
    )
    add("")
    for line in across(outcomes, amplitudes):
        add(f"- {line}")
    add("")
    for o in outcomes:
        sc = o.scenario
        lines += scenario_head(f"### {robot_name(sc.robot)} ({n_joints(o)} joints): `{sc.id}`", sc)
        add("Findings (computed from the numbers below):")
        add("")
        for f in findings(o, (amplitudes or {}).get(sc.id)):
            add(f"- {f}")
        add("")
        if o.claims:
            add("The paper's question on this arm (verdicts computed from the runs below):")
            add("")
            lines += claims_lines(o)
        lines += figure_lines(o, out_dir)
        if any("ee_rms_mm" in r["metrics"] for r in o.runs.values()):
            add(
                "In task space (the tool frame of the true arm against the reference's, `e_p = p − p_ref`, "
                "`e_R` the angle of `R_refᵀ R`; saturated: some joint's command beyond its limit; recovery: "
                "the longest time from the end of a saturation episode until ‖e_p‖ ≤ 1 mm):"
            )
            add("")
            add(markdown_table(*task_rows(o)))
            add("")
        gains = gain_rows(o)
        if gains[1]:
            add(
                "Gains of the tuned runs (each law tuned with the same budget on this scenario, one value of each "
                'gain for every joint; docs/tuning.md, "The saturation scenarios") beside the robot FMU\'s defaults:'
            )
            add("")
            add(markdown_table(*gains))
            add("")
        lines += runs_lines(o, _plant_wall)
    if checks:
        add("### The robots' SSP archives in fmpy and libcosim")
        add("")
        add(
            "`dist/<Robot>/<scenario>.ssp` (run named in `[ssp]`), checked as the 2-link archives above: fmpy's and "
            "libcosim's Jacobi masters against the harness's Jacobi master set up as each tool is."
        )
        add("")
        lines += crosscheck_table(checks)
        add("")
    return lines
