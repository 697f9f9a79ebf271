"""Order slots: system labels composed from what the user named, learned as templates
that the policy fills (``_slots``)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

from dmpl_core import load_program, validate
from dmpl_core.synthesis import (
    ModelReplayer,
    PolicyReplayer,
    Transcript,
    evaluate,
    load_transcripts,
    synthesize,
)
from dmpl_core.synthesis._slots import learn_slots, template_of
from dmpl_core.synthesis.emit import KEEPS_TRACK, rules_at


def _train(data_dir: Path) -> list[Transcript]:
    return load_transcripts([data_dir / "cake"])[:4]


def _chocolate_layer(train: list[Transcript]) -> Transcript:
    """cake-03 (a vanilla layer cake) ordered in chocolate: an order no transcript has whole,
    of a flavour and a type the training transcripts name."""
    three = next(t for t in train if t.id == "cake-03")
    swap = {"statement.flavor.vanilla": ("statement.flavor.chocolate", "chocolate please"),
            "statement.cake.ready.vanilla.layer": ("statement.cake.ready.chocolate.layer",
                                                   "Your chocolate layer cake is ready!")}
    turns = tuple(replace(x, intent=swap[x.intent][0], text=swap[x.intent][1])
                  if x.intent in swap else x for x in three.turns)
    return replace(three, id="chocolate-layer", turns=turns)


def test_slots_are_the_values_the_user_named_joined_by_where_they_stand(data_dir: Path) -> None:
    scheme = learn_slots(_train(data_dir))
    assert scheme is not None
    by_name = {s.name: s for s in scheme.slots}
    # named after the word before it in the users' labels (statement.flavor.*)
    flavor = by_name["flavor"]
    # lemon is never in a system label: it joins as the users name it where the others stand
    assert set(flavor.values) == {"chocolate", "lemon", "strawberry", "vanilla"}
    assert {v for s in scheme.slots for v in s.values} >= {"cake", "cupcakes", "layer"}
    three = next(t for t in _train(data_dir) if t.id == "cake-03")
    said = [x for x in scheme.templated(three).turns if x.speaker == "system"]
    ready = said[-2]
    product = scheme.slot_of("cake")
    kind = scheme.slot_of("layer")
    assert product is not None and kind is not None
    assert ready.intent == f"statement.{{{product.name}}}.ready.{{flavor}}.{{{kind.name}}}"
    assert ready.text is not None and "{flavor}" in ready.text
    # a label the user never named a part of stays whole
    assert said[0].intent == "greeting.hello"
    assert scheme.fill(ready.intent, scheme.heard(scheme.initial(), "statement.flavor.lemon")
                       ) == f"statement.{product.default}.ready.lemon.{kind.default}"


def test_an_order_never_seen_whole_is_said_with_its_own_values(data_dir: Path) -> None:
    train = _train(data_dir)
    new = _chocolate_layer(train)
    said = {}
    for slots in (False, True):
        s = synthesize(train, seed=0, order_slots=slots)
        policy = evaluate(PolicyReplayer(load_program(s.document)), [new])["transcripts"][0]
        model = evaluate(ModelReplayer(s.graph, s.rules), [new])["transcripts"][0]
        # the executor fills the templates exactly as the emitted document does
        assert policy["teacher_forced"] == model["teacher_forced"]
        assert policy["free_run"] == model["free_run"]
        said[slots] = [p["predicted"] for p in policy["teacher_forced"]
                       if p["actual"] == "statement.cake.ready.chocolate.layer"]
    assert said[False] == ["statement.cake.ready.vanilla.layer"]  # whole labels: one it saw
    assert said[True] == ["statement.cake.ready.chocolate.layer"]


def test_a_slotted_policy_validates_and_keeps_its_slots_with_the_bookkeeping(
        data_dir: Path) -> None:
    doc = synthesize(_train(data_dir), seed=0, order_slots=True).document
    assert validate(doc).valid
    assert doc["fluents"]["flavor"] == "chocolate"  # the most used value until one is named
    before = doc["main"]["@do"][:rules_at(doc)]
    notes = [x["note"] for block in before for x in block["@do"] if "note" in x]
    assert any(n.startswith(f"{KEEPS_TRACK}: the flavor the user named last") for n in notes)
    acts = [x["@act"] for b in doc["main"]["@do"][rules_at(doc)]["@fork"] for x in b["@do"]
            if "@act" in x]
    # the announcements: label and words both filled, in the studio's say-template form
    ready = [a for a in acts if "{flavor}" in (template_of(a["`intent`"]) or "")]
    assert ready and all(["to_str", "flavor"] in a["`text`"] for a in ready)
    assert all("{flavor}" in (template_of(a["`text`"]) or "") for a in ready)


def test_logs_without_composed_labels_learn_as_before(data_dir: Path) -> None:
    star = load_transcripts([data_dir / "star"])
    assert learn_slots(star) is None
    assert (synthesize(star, seed=0, order_slots=True).document
            == synthesize(star, seed=0, order_slots=False).document)


class _Counted:
    """A transcript source that counts how often it is read."""

    def __init__(self, transcripts: list[Transcript]) -> None:
        self.transcripts, self.passes = transcripts, 0

    def __iter__(self) -> Iterator[Transcript]:
        self.passes += 1
        return iter(self.transcripts)


def test_a_log_with_slots_is_read_once_more_templated_and_one_without_as_before(
        data_dir: Path) -> None:
    for log, slots in ((_train(data_dir), True), (load_transcripts([data_dir / "star"]), False)):
        on, off = _Counted(log), _Counted(log)
        assert (synthesize(on, seed=0).graph.slots is not None) == slots
        synthesize(off, seed=0, order_slots=False)
        assert on.passes == off.passes + slots
