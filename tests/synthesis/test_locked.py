"""Ours + Human: synthesis from a base policy keeps its locked statements (docs/synthesis.md)."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from dmpl_core import Session, load_program
from dmpl_core.errors import ValidationError
from dmpl_core.examples import example_path
from dmpl_core.synthesis import Options, load_transcripts, synthesize
from dmpl_core.synthesis._slots import template_of
from dmpl_core.synthesis.emit import rules_at, rules_of
from dmpl_core.synthesis.transcripts import Transcript
from dmpl_core.validation import parse_json_text, validate

from ._cake_intents import with_intents

FAST = Options(iterations=200, chains=1)
PLAN = "/main/@do/3/@fork/11/@fork"
GREET = f"{PLAN}/0"
HEALTH = "/main/@do/2"
BYE = "/main/@do/3/@fork/0"


def _train(data_dir: Path) -> list[Transcript]:
    return load_transcripts([data_dir / "cake"])[:4]


def _human() -> dict[str, Any]:
    return with_intents(parse_json_text(example_path("cake_vendor").read_text("utf-8")))


def _at(doc: Any, ptr: str) -> Any:
    for part in ptr.strip("/").split("/"):
        doc = doc[int(part)] if isinstance(doc, list) else doc[part]
    return doc


def _lock(doc: dict[str, Any], *pointers: str, mark: str = "[locked]") -> dict[str, Any]:
    out = copy.deepcopy(doc)
    for ptr in pointers:
        node = _at(out, ptr)
        node["note"] = f"{mark} {node.get('note', '')}"
    return out


def _contains(doc: Any, part: Any) -> bool:
    if doc == part:
        return True
    if isinstance(doc, dict):
        return any(_contains(v, part) for v in doc.values())
    if isinstance(doc, list):
        return any(_contains(v, part) for v in doc)
    return False


def test_locked_statements_are_kept_verbatim_with_what_they_need(data_dir: Path) -> None:
    base = _lock(_human(), GREET, HEALTH, BYE)
    out = synthesize(_train(data_dir), seed=0, options=FAST, base=base)
    doc = out.document
    assert validate(doc).valid
    for ptr in (GREET, HEALTH, BYE):
        assert _contains(doc["main"], _at(base, ptr)), ptr
    main = doc["main"]["@do"]
    # a locked statement that is not a branch runs every pass, before the learned fork
    assert main[rules_at(doc) - 1] == _at(base, HEALTH)
    fork = rules_of(doc)
    assert [b["note"] for b in fork[:2]] == [f"[locked] kept from the base: {BYE}",
                                             f"[locked] kept from the base: {GREET}"]
    assert fork[1]["@do"][-1] == _at(base, GREET)
    # fluents, utility and intents the locked statements read stay defined
    for name in ("greeted", "health_ok", "product", "cavities", "diabetic", "sugarless_ok"):
        assert doc["fluents"][name] == base["fluents"][name]
    assert {"if": "greeted", "reward": 10} in doc["utility"]
    assert set(base["intents"]["greeting.bye"]) <= set(doc["intents"]["greeting.bye"])
    assert "menu" not in doc["fluents"]  # nothing locked reads it
    assert out.report["locked"] == [HEALTH, BYE, GREET]


def test_a_locked_branch_takes_precedence_over_the_learned_one(data_dir: Path) -> None:
    doc = synthesize(_train(data_dir), seed=0, options=FAST,
                     base=_lock(_human(), GREET)).document
    acts = Session(load_program(doc), seed=0).start().acts
    intents = [a["intent"] for a in acts]
    # the human's one-act greeting, and not the learned hello + welcome after it
    assert intents == ["greeting.hello"]
    assert acts[0]["text"] == "Hi there! Welcome to our bakery."
    # teacher forcing cannot take the learned greeting where the locked one applies
    learned = [b for b in rules_of(doc)[1:] if b["@do"] and (template_of(
        b["@do"][0].get("@act", {}).get("`intent`")) or "").startswith("greeting.")]
    assert learned and all(b["if"][-1] == ["!", ["!", "greeted"]] for b in learned)
    plain = synthesize(_train(data_dir), seed=0, options=FAST).document
    plain_intents = [a["intent"] for a in Session(load_program(plain), seed=0).start().acts]
    assert plain_intents == ["greeting.hello", "greeting.welcome", "question.what.user-wants"]


def test_synthesis_from_a_base_is_deterministic_and_stable(data_dir: Path) -> None:
    train, base = _train(data_dir), _lock(_human(), GREET, BYE)
    a = synthesize(train, seed=3, options=FAST, base=base).document
    b = synthesize(train, seed=3, options=FAST, base=base).document
    assert json.dumps(a) == json.dumps(b)
    again = synthesize(train, seed=3, options=FAST, base=a).document
    assert rules_of(again)[:2] == rules_of(a)[:2]


def test_a_bad_lock_is_reported_with_its_pointer(data_dir: Path) -> None:
    base = _lock(_human(), GREET, mark="[Locked]")
    warning = [i for i in validate(base).warnings if i.code == "bad_lock"]
    assert [i.pointer for i in warning] == [f"{GREET}/note"]
    assert warning[0].suggestion == 'write the note as "[locked] greet"'
    with pytest.raises(ValidationError) as exc:
        synthesize(_train(data_dir), seed=0, options=FAST, base=base)
    assert exc.value.issues[0].pointer == f"{GREET}/note"


def test_a_lock_outside_main_or_a_clash_is_an_error(data_dir: Path) -> None:
    base = _human()
    base["components"] = {"Hi": {"note": "[locked] hi", "@act": "`hi`"}}
    with pytest.raises(ValidationError) as exc:
        synthesize(_train(data_dir), seed=0, options=FAST, base=base)
    assert exc.value.issues[0].pointer == "/components/Hi/note"
    clash = _human()
    clash["fluents"]["burst"] = 0
    clash["main"]["@do"].insert(0, {"note": "[locked]", "@set": "`burst`", "val": 1})
    with pytest.raises(ValidationError) as exc:
        synthesize(_train(data_dir), seed=0, options=FAST, base=clash)
    assert (exc.value.issues[0].pointer, exc.value.issues[0].code) == ("/main/@do/0", "lock_clash")


def test_a_base_without_locks_warns_and_an_invalid_one_is_refused(data_dir: Path) -> None:
    out = synthesize(_train(data_dir), seed=0, options=FAST, base=_human())
    assert "the base policy has no locked statement: nothing of it is kept" in out.warnings
    with pytest.raises(ValidationError):
        synthesize(_train(data_dir), seed=0, options=FAST, base={"dmpl": "1.0"})
