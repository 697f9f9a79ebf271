"""Parity with the W3C DMS report (semantics §10): every tutorial example, compiled by this
compiler and by the report's own, runs here as the report's runtime runs it.

For each example: both compilers' DMPL run on this interpreter, and the W3C compiler's DMPL runs
on the W3C reference runtime (WebAssembly, through Node) with the same scripted inputs. The acts
must be equal, except where §10.6 says why: numbers keep their JSON text form here ("1", not
"1.0"); a program that never waits runs until this interpreter's act budget per turn, while the
reference runs one pass per tick (so one act list is a prefix of the other); unseeded randomness
(the reference has no seed) is compared by the set an act is drawn from.
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import textwrap
from pathlib import Path
from typing import Any

import pytest

from dmpl_core import load_program
from dmpl_core.dms import compile_dms
from dmpl_core.limits import Limits
from dmpl_core.session import Session

HERE = Path(__file__).parent / "dms"
TUTORIAL = HERE / "tutorial"
REFERENCE = Path(__file__).resolve().parents[3] / "shared" / "reference" / "w3c-dms"
NUMBERS = list(range(1, 58))
TICKS = 12  # reference passes per step (the report's page ticks every 200 ms)
MAX_ACTS = 12  # this interpreter's act budget per turn, for programs that never wait

# As the report lays them out: main.dms with its components, and fragments that continue 31.
COMPONENTS = {50: {"math": 49}, 52: {"wash_dishes": 51}, 53: {"decision": 54}}
CONTINUES = {32: 31, 33: 31}
# Guesses that can never win (the secret is in 1..100), so that the dialogue is deterministic.
INPUTS: dict[int, list[str]] = {1: ["7", "hello"], 2: ["0", "101", "500"],
                                47: ["saturn", "jupiter", "pluto"], 48: ["Hello", "bye"],
                                57: ["Rome", "Paris"]}
# Examples that only set variables: run again with `act [names]` appended, so that what they
# compute every pass is compared too.
SHOWN: dict[int, list[str]] = {5: ["dog_name"], 6: ["dog_name"], 11: ["x"], 12: ["x"],
                               13: ["x"], 16: ["current_thought"], 17: ["a_bunch_of_stuff"],
                               18: ["student_grades"], 27: ["x", "y", "z"], 49: ["pi"],
                               51: ["num_dishes"]}
# How far a shown run agrees, and why it differs after (neither is in the tutorial's text):
AGREE_FOR = {
    # Past the preferred x = 10 the learned utility is flat here (a potential clamps beyond the
    # situations the pairs name, §6.4), so the counter goes on up; the runtime's keeps falling,
    # so it turns back at 11.
    12: 6,
    # Once x = 5 both neighbours are worth the same: the runtime breaks the tie at random
    # (unseeded), this interpreter by document order (§6.3); up to 5 the choice is clear.
    13: 2,
}
DIFFERS_AFTER = {12}  # deterministic on both sides, so it must differ after the agreed part
_RANKINGS = {json.dumps({"lonzo": 2}), json.dumps({"zion": 1})}
# Acts drawn at random (pick / depth 0) from these sets, unseeded on the reference's side.
RANDOM: dict[int, set[str]] = {
    10: {json.dumps("Let's talk about animals."), json.dumps("Let's talk about colors.")},
    23: {json.dumps(f"{g} Naitian") for g in ("Greetings", "Howdy", "Sup")},
    31: _RANKINGS, 32: _RANKINGS, 33: _RANKINGS,
}


def source(n: int) -> str:
    text = (TUTORIAL / f"{n:02d}.dms").read_text(encoding="utf-8")
    if n in CONTINUES:
        text = source(CONTINUES[n]) + "\n" + text
    return text


def shown_source(n: int) -> str:
    return source(n) + "\nact [" + ", ".join(SHOWN[n]) + "]\n"


VARIANTS: list[tuple[int, str]] = [(n, "") for n in NUMBERS] + [(n, "shown") for n in SHOWN]


def components(n: int) -> dict[str, str]:
    return {name: source(k) for name, k in COMPONENTS.get(n, {}).items()}


def test_the_tutorial_copies_are_all_here() -> None:
    assert [p.stem for p in sorted(TUTORIAL.glob("*.dms"))] == [f"{n:02d}" for n in NUMBERS]


@pytest.mark.parametrize("n", NUMBERS)
def test_every_tutorial_example_compiles_and_validates(n: int) -> None:
    comps = components(n)
    doc = compile_dms(source(n), f"{n:02d}.dms",
                      lambda name: (comps[name], name) if name in comps else None)
    load_program(doc)  # raises ValidationError with pointers if it does not validate


# -- against the W3C tools -------------------------------------------------------------------


def _reference_or_skip() -> Path:
    if not REFERENCE.is_dir():
        pytest.skip(f"the W3C reference tools are not beside the checkout ({REFERENCE})")
    if shutil.which("node") is None:
        pytest.skip("Node is not installed: the W3C reference tools run in Node")
    return REFERENCE


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """Every example through the W3C compiler and runtime, in one Node process."""
    ref = _reference_or_skip()
    jobs = [{"source": shown_source(n) if v else source(n), "components": components(n),
             "ticks": TICKS, "inputs": INPUTS.get(n, [])} for n, v in VARIANTS]
    path = tmp_path_factory.mktemp("w3c") / "jobs.json"
    path.write_text(json.dumps(jobs), encoding="utf-8")
    out = subprocess.run(["node", str(HERE / "w3c_tools.js"), str(ref), str(path)],
                         capture_output=True, text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    results: list[dict[str, Any]] = json.loads(out.stdout)
    return results


def test_the_copies_match_the_report() -> None:
    ref = _reference_or_skip()
    page = (ref / "index.html").read_text(encoding="utf-8")
    blocks = re.findall(r'<pre class="example">(.*?)</pre>', page, flags=re.S)
    assert [textwrap.dedent(html.unescape(b)).strip() + "\n" for b in blocks] == [
        (TUTORIAL / f"{n:02d}.dms").read_text(encoding="utf-8") for n in NUMBERS]


def _number_text(v: Any) -> Any:
    """§10.6: the reference writes the number 1 as the text "1.0"; here it is "1". And its
    numbers are JavaScript's, with no 2.0 apart from 2."""
    if isinstance(v, str) and re.fullmatch(r"-?\d+\.0", v):
        return v[:-2]
    if isinstance(v, float) and v.is_integer():
        return int(v)
    if isinstance(v, list):
        return [_number_text(x) for x in v]
    if isinstance(v, dict):
        return {k: _number_text(x) for k, x in v.items()}
    return v


def _shown(n: int, acts: list[Any]) -> list[str]:
    out = []
    for a in acts:
        text = json.dumps(_number_text(a), sort_keys=True)
        out.append("<random>" if text in RANDOM.get(n, set()) else text)
    return out


def run_here(doc: Any, inputs: list[str]) -> list[tuple[list[Any], bool]]:
    """(acts, never waited) for the start and each input, on this interpreter."""
    session = Session(load_program(doc), seed=0, limits=Limits(max_acts=MAX_ACTS))
    steps = []
    for k in range(len(inputs) + 1):
        turn = session.start() if k == 0 else session.input(text=inputs[k - 1])
        budget = any(e["type"] == "diagnostic" and e["code"] == "budget_exhausted"
                     for e in turn.events)
        steps.append((turn.acts, budget))
        if session.status == "ended":
            steps += [([], False)] * (len(inputs) - k)
            break
    return steps


def reference_steps(trace: list[dict[str, Any]], inputs: list[str]) -> list[list[Any]]:
    steps: list[list[Any]] = [[]]
    for line in trace:
        if "input" in line:
            steps.append([])
        elif "act" in line:
            steps[-1].append(line["act"])
    assert len(steps) == len(inputs) + 1
    return steps


@pytest.mark.parametrize(("n", "variant"), VARIANTS,
                         ids=[f"{n:02d}{'-' + v if v else ''}" for n, v in VARIANTS])
def test_parity_with_the_reference(n: int, variant: str, reference: list[dict[str, Any]]) -> None:
    ref = reference[VARIANTS.index((n, variant))]
    comps = components(n)
    text = shown_source(n) if variant else source(n)
    mine = compile_dms(text, f"{n:02d}.dms",
                       lambda name: (comps[name], name) if name in comps else None)
    if ref["compile_error"] is not None:
        # 03 is only a comment: the report's compiler needs at least one statement.
        assert n == 3 and mine == {"dmpl": "1.0", "main": {"@do": []}}, ref["compile_error"]
        return
    theirs = {"dmpl": "1.0", "main": ref["main"]}
    if ref["components"]:
        theirs["components"] = ref["components"]
    inputs = INPUTS.get(n, [])
    here_mine = run_here(mine, inputs)
    here_theirs = run_here(theirs, inputs)
    # The same source compiled two ways behaves the same here.
    assert [_shown(n, a) for a, _ in here_mine] == [_shown(n, a) for a, _ in here_theirs]
    for k, ((acts, never_waited), w3c) in enumerate(
            zip(here_mine, reference_steps(ref["trace"], inputs), strict=True)):
        ours, theirs_acts = _shown(n, acts), _shown(n, w3c)
        where = f"example {n:02d}{' (' + variant + ')' if variant else ''}, step {k} ({'start' if k == 0 else repr(inputs[k - 1])})"
        if variant and n in AGREE_FOR:
            assert len(ours) >= AGREE_FOR[n] and len(theirs_acts) >= AGREE_FOR[n], where
            assert ours[:AGREE_FOR[n]] == theirs_acts[:AGREE_FOR[n]], where
            if n in DIFFERS_AFTER:
                assert ours != theirs_acts, f"{where}: agrees all along now; drop AGREE_FOR[{n}]"
        elif never_waited:
            shorter = min(len(ours), len(theirs_acts))
            assert shorter > 0 or (not ours and not theirs_acts), where
            assert ours[:shorter] == theirs_acts[:shorter], where
        else:
            assert ours == theirs_acts, where
