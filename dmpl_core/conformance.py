"""The conformance harness: run DMPL cases (the format of the shared conformance corpus)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import DmplError, ValidationError
from .limits import Limits
from .program import load_program
from .session import Session, Turn
from .validation import validate
from .values import equal


@dataclass
class CaseResult:
    name: str
    source: str
    passed: bool
    failures: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "source": self.source, "passed": self.passed, "failures": self.failures}


def _show(v: Any) -> str:
    return json.dumps(v, ensure_ascii=False, sort_keys=True)


def _expect(failures: list[str], where: str, what: str, want: Any, got: Any) -> None:
    if not equal(want, got):
        failures.append(f"{where}: {what}\n    expected {_show(want)}\n    got      {_show(got)}")


def play_step(session: Session, step: dict[str, Any]) -> Turn:
    """Do what a case's step says: start ``session``, or deliver the step's input."""
    if step.get("start"):
        return session.start()
    inp = step["input"]
    return session.input(text=inp.get("text"), intent=inp.get("intent"),
                         entities=inp.get("entities"))


def run_case(case: dict[str, Any], source: str = "<case>") -> CaseResult:
    """Run one executable case; a failure lists each difference in words."""
    name = str(case.get("name", source))
    failures: list[str] = []
    try:
        program = load_program(case["program"])
        session = Session(program, seed=0, limits=Limits.from_json(case.get("limits")))
    except (DmplError, KeyError) as e:
        return CaseResult(name, source, False, [f"the program does not load: {e}"])
    for n, step in enumerate(case.get("steps", []), 1):
        where = f"step {n}"
        try:
            turn = play_step(session, step)
        except DmplError as e:
            failures.append(f"{where}: raised {type(e).__name__}: {e}")
            break
        if "acts" in step:
            _expect(failures, where, "acts", step["acts"], turn.acts)
        if "status" in step:
            _expect(failures, where, "status", step["status"], turn.status)
        for var, value in (step.get("vars") or {}).items():
            _expect(failures, where, f"variable {var}", value, session.variables.get(var))
        if "result" in step:
            _expect(failures, where, "result", step["result"], session.result)
        if "diagnostics" in step:
            got = sorted({e["code"] for e in turn.events if e["type"] == "diagnostic"})
            _expect(failures, where, "diagnostics", sorted(set(step["diagnostics"])), got)
        if "errors" in step:
            got_errors = [
                {"code": e["code"], "pointer": e["pointer"]} for e in turn.events if e["type"] == "error"
            ]
            _expect(failures, where, "errors", step["errors"], got_errors)
    return CaseResult(name, source, not failures, failures)


def run_invalid_cases(doc: dict[str, Any], source: str) -> list[CaseResult]:
    """Programs that validation must reject, each at a pointer with a message containing a text."""
    results = []
    for case in doc.get("cases", []):
        name = str(case.get("name", "?"))
        report = validate(case.get("program"))
        want_ptr = case.get("pointer", "")
        want_text = str(case.get("contains", "")).casefold()
        hits = [e for e in report.errors if e.pointer == want_ptr and want_text in e.message.casefold()]
        failures = []
        if not hits:
            got = "; ".join(f"{e.pointer or '/'}: {e.message}" for e in report.errors) or "no errors"
            failures.append(
                f"expected an error at {want_ptr or '/'} mentioning {case.get('contains', '')!r}; got {got}"
            )
        else:
            try:
                load_program(case.get("program"))
                failures.append("load_program accepted it")
            except ValidationError:
                pass
        results.append(CaseResult(name, source, not failures, failures))
    return results


def run_file(path: str | Path) -> list[CaseResult]:
    """Run every case in a file; a file that cannot be read is one failing case."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        return [CaseResult(p.name, str(p), False, [f"cannot read the case: {e}"])]
    if isinstance(doc, dict) and "cases" in doc and "program" not in doc:
        return run_invalid_cases(doc, str(p))
    if not isinstance(doc, dict) or "program" not in doc:
        return [CaseResult(p.name, str(p), False, ["not a conformance case (no 'program')"])]
    return [run_case(doc, str(p))]
