"""A reader that sees the dialogue state, simulated (issue 10, item 5): the NLU's reading of
a user turn restricted to, or re-weighted by, the pseudo-intents that followed the system's
last act in the training transcripts (docs/synthesis.md, "A reader that sees the dialogue
state, measured"). Nothing of it is in the language: this measures what it would give.

    python bench/state_reader.py STAR_DIR [--seed S] [--quick] [--reading] [--turns]

Per STAR task, the policy is synthesized with today's settings and scored by the executor of
``_model.py`` (the interpreter's predictions) with each reader of ``READERS``: ``test:`` rows
read so at test time. (The seventh session also read so in synthesis's cross-readings, the
``both:`` rows of docs/synthesis.md; since synthesis reads its log as a stream, a fold reads
each distinct text once whatever it answered, and that variant is gone with the list it
patched.) Then the leave-one-task-out summary (each task scored by the reader the other five score best with).
``--reading`` prints the reading alone instead (top-1 against each test turn's
pseudo-intent, no policy) and how today's misreadings split.
"""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dmpl_core import load_program
from dmpl_core.nlu import ExampleClassifier
from dmpl_core.synthesis import (
    ModelReplayer,
    Transcript,
    Turn,
    evaluate,
    force,
    load_transcripts,
    pseudo_intent,
    synthesize,
)
from dmpl_core.synthesis.model_replay import ModelSegment

GAP = "?"  # the act before the user turn was not labelled: no row of the table
Table = dict[str | None, Counter[str]]  # last act (None: the start) -> pseudo-intents after it
Reader = tuple[str, float]  # (mode, its weight)

READERS: tuple[Reader, ...] = (
    ("plain", 0.0), ("restrict", 0.0), ("restrict_any", 0.0), ("restrict_or_plain", 0.0),
    ("plain_or_restrict", 0.0), ("prior", 0.05), ("prior", 0.1), ("prior", 0.15), ("prior", 0.25),
    ("bonus", 0.05), ("bonus", 0.1), ("bonus", 0.2), ("unexpected_unread", 0.0),
)
"""plain: today's reading. restrict: the best label among those seen after the last act (at
the threshold); restrict_any: the same whatever its score; restrict_or_plain: the restricted
label when it clears the threshold, else today's; plain_or_restrict: today's reading, else (unread)
the restricted label whatever its score. prior b: the best score + b × P(label | last
act), its confidence the label's own score; bonus b: score + b for a label seen after the act;
unexpected_unread: today's reading, dropped when its label never followed the act."""

def last_act(turns: Sequence[Turn], i: int) -> str | None:
    """The system act the user turn ``i`` answers (None at the start, ``GAP`` unlabelled)."""
    for turn in reversed(turns[:i]):
        if turn.speaker == "system":
            return turn.intent if turn.labelled and turn.intent else GAP
    return None


def user_rows(transcripts: Sequence[Transcript]) -> list[tuple[str, str, str | None]]:
    """(pseudo-intent, text, last act) of every unlabelled user turn that has one."""
    out = []
    for t in transcripts:
        for i, turn in enumerate(t.turns):
            if turn.speaker == "user" and not turn.intent and turn.text:
                label = pseudo_intent(t.turns, i)
                if label is not None:
                    out.append((label, turn.text, last_act(t.turns, i)))
    return out


def table(rows: Sequence[tuple[str, str, str | None]]) -> Table:
    out: Table = {}
    for label, _, last in rows:
        out.setdefault(last, Counter())[label] += 1
    return out


def read(nlu: ExampleClassifier, counts: Counter[str] | None, text: str, reader: Reader,
         threshold: float) -> tuple[str | None, float]:
    """The state-aware reading of ``text`` (today's where the act has no row)."""
    mode, b = reader
    plain = nlu.classify(text)
    if plain[0] is not None and plain[1] < threshold:
        plain = (None, plain[1])
    if mode == "plain" or not counts:
        return plain
    if mode == "unexpected_unread":
        return plain if plain[0] in counts else (None, plain[1])
    if mode == "plain_or_restrict" and plain[0] is not None:
        return plain
    reading = nlu.understand(text)
    if reading.exact:
        owners = [x for x in (reading.intent, reading.runner_up) if x is not None]
        expected = [x for x in owners if x in counts]
        if expected or not mode.startswith("restrict"):
            return (expected or owners)[0], reading.confidence
    scores = nlu.scores(text)
    total = sum(counts.values())
    if mode.startswith("restrict") or mode == "plain_or_restrict":
        key = {x: s for x, s in scores.items() if x in counts} or scores
    elif mode == "prior":
        key = {x: s + b * counts.get(x, 0) / total for x, s in scores.items()}
    else:  # bonus
        key = {x: s + (b if x in counts else 0.0) for x, s in scores.items()}
    best = max(sorted(key), key=lambda x: key[x])  # ties: the label that sorts first
    score = scores[best]
    if score > 0.0 and (score >= threshold or mode in ("restrict_any", "plain_or_restrict")):
        return best, score
    if mode == "restrict_or_plain":
        return plain
    return None, score


class StateNlu:
    """An NLU (``classify``) that reads with the act the executor's current step ends with."""

    def __init__(self, nlu: ExampleClassifier, expected: Table, reader: Reader) -> None:
        self.nlu, self.expected, self.reader = nlu, expected, reader
        self.last: str | None = None

    def classify(self, text: str) -> tuple[str | None, float]:
        return read(self.nlu, self.expected.get(self.last), text, self.reader,
                    self.nlu.threshold)


class StateReplayer(ModelReplayer):
    """``ModelReplayer`` whose reading of each user turn sees the step it arrives in."""

    def __init__(self, s: Any, nlu: StateNlu) -> None:
        super().__init__(s.graph, s.rules, nlu=nlu)
        self.state_nlu = nlu
        self.step_of = {self.c.bit[f"at:{i}"]: i for i in range(len(s.graph.patterns))}

    def _open(self, state: Any, turn: Turn | None) -> ModelSegment:
        bits = self.c.initial if state is None else state[0]
        step = self.step_of.get(bits & self.c.at_all)
        self.state_nlu.last = None if step is None else self.graph.patterns[step].acts[-1]
        return ModelSegment(self, state, None if turn is None else self._label(turn))

    def teacher_forced(self, t: Transcript) -> list[Any]:
        return force(t, self._open, self.max_runs)

    def free_run(self, t: Transcript) -> list[str | None]:
        out: list[str | None] = []
        state: Any = None
        for turn in [None, *(x for x in t.turns if x.speaker != "system")]:
            parse = self._open(state, turn).replay(())  # no script: the greedy choices
            out.extend(parse.acts)
            state = parse.state
        return out


def name(reader: Reader) -> str:
    mode, b = reader
    return "test:" + mode + (f" {b:g}" if b else "")


QUICK: tuple[Reader, ...] = (("plain", 0.0), ("prior", 0.1), ("bonus", 0.1))
"""``--quick``: today's reader and the two best of each kind at seed 0 (for other seeds)."""


def policies(star: Path, seed: int, quick: bool = False
             ) -> dict[str, dict[str, tuple[float, float]]]:
    scores: dict[str, dict[str, tuple[float, float]]] = {}
    for d in sorted(p for p in star.iterdir() if p.is_dir()):
        train, test = load_transcripts([d / "train"]), load_transcripts([d / "test"])
        expected = table(user_rows(train))
        row: dict[str, tuple[float, float]] = {}
        s = synthesize(train, seed=seed)
        nlu = load_program(s.document).classifier
        for r in QUICK if quick else READERS:
            got = evaluate(StateReplayer(s, StateNlu(nlu, expected, r)), test)["summary"]
            row["today" if r == ("plain", 0.0) else name(r)] = (got["accuracy"], got["alignment"])
        # the simulation reproduces the executor to the digit
        plain = evaluate(ModelReplayer(s.graph, s.rules, nlu=nlu), test)["summary"]
        assert (plain["accuracy"], plain["alignment"]) == row["today"]
        scores[d.name] = row
        print(d.name, flush=True)
    return scores


def summary(scores: dict[str, dict[str, tuple[float, float]]]) -> None:
    tasks = list(scores)
    keys = list(scores[tasks[0]])
    print("| reader | " + " | ".join(tasks) + " | mean |")
    for k in keys:
        acc = sum(scores[t][k][0] for t in tasks) / len(tasks)
        aln = sum(scores[t][k][1] for t in tasks) / len(tasks)
        print(f"| {k} | " + " | ".join(f"{scores[t][k][0]:.3f}" for t in tasks)
              + f" | {acc:.3f} / {aln:+.3f} |")
    loto(scores, keys, "all")


def loto(scores: dict[str, dict[str, tuple[float, float]]], grid: list[str], label: str) -> None:
    held = []
    chosen = []
    for t in scores:
        others = [o for o in scores if o != t]

        def elsewhere(k: str, others: list[str] = others) -> float:
            return round(sum(scores[o][k][0] for o in others) / len(others), 9)

        best = max(grid, key=lambda k: (elsewhere(k), -grid.index(k)))
        held.append(scores[t][best])
        chosen.append(f"{t}: {best}")
    acc = sum(a for a, _ in held) / len(held)
    aln = sum(b for _, b in held) / len(held)
    print(f"loto ({label}): {acc:.3f} / {aln:+.3f}   chosen: " + "; ".join(chosen))


def reading(star: Path) -> None:
    """Top-1 reading (threshold 0) and at 0.3, per task; today's misreadings split."""
    from dmpl_core.synthesis.emit import MAX_EXAMPLES

    pooled: Counter[str] = Counter()
    for d in sorted(p for p in star.iterdir() if p.is_dir()):
        train = user_rows(load_transcripts([d / "train"]))
        test = user_rows(load_transcripts([d / "test"]))
        examples: dict[str, list[str]] = {}
        for label, text, _ in train:
            here = examples.setdefault(label, [])
            if text not in here and len(here) < MAX_EXAMPLES:  # as the document keeps them
                here.append(text)
        nlu = ExampleClassifier(examples, threshold=0.0)
        expected = table(train)
        c: Counter[str] = Counter()
        for label, text, last in test:
            counts = expected.get(last)
            seen = counts is not None and label in counts
            got = nlu.classify(text)[0]
            restricted = read(nlu, counts, text, ("restrict_any", 0.0), 0.0)[0]
            c["turns"] += 1
            c["right"] += got == label
            c["true label seen after the act"] += seen
            c["wrong, both seen after the act"] += (got != label and seen and counts is not None
                                                     and got in counts)
            c["wrong, only the true one seen (fixable)"] += (got != label and seen
                                                              and not (counts and got in counts))
            c["restricted right"] += restricted == label
            c["restricted gains"] += restricted == label and got != label
            c["restricted loses"] += restricted != label and got == label
            for r in (("plain", 0.0), ("restrict", 0.0), ("prior", 0.1), ("bonus", 0.1)):
                c[f"at 0.3, {r[0]}"] += read(nlu, counts, text, r, 0.3)[0] == label
        pooled.update(c)
        show(d.name, c)
    show("pooled", pooled)


def turns(star: Path, seed: int, reader: Reader) -> None:
    """Turn by turn, after a user utterance: readings and predictions that ``reader`` (at
    test time) changes against today's."""
    c: Counter[str] = Counter()
    for d in sorted(p for p in star.iterdir() if p.is_dir()):
        train, test = load_transcripts([d / "train"]), load_transcripts([d / "test"])
        expected = table(user_rows(train))
        s = synthesize(train, seed=seed)
        nlu = load_program(s.document).classifier
        for t in test:
            seen: dict[str, dict[int, str]] = {}
            predicted: dict[str, dict[int, tuple[str | None, str]]] = {}
            for key, r in (("today", ("plain", 0.0)), ("state", reader)):
                reads = seen.setdefault(key, {})
                state_nlu = LoggedNlu(nlu, expected, r, reads, t)
                got = StateReplayer(s, state_nlu).teacher_forced(t)
                predicted[key] = {i: (p, a) for i, p, a in got}
            for i, (before, actual) in predicted["today"].items():
                user = i - 1
                if i == 0 or t.turns[user].speaker != "user" or t.turns[user].intent:
                    continue
                truth = pseudo_intent(t.turns, user)
                r0, r1 = seen["today"].get(user), seen["state"].get(user)
                after = predicted["state"][i][0]
                c["turns"] += 1
                c["read right, today"] += r0 == truth
                c["read right, state-aware"] += r1 == truth
                c["reading newly right"] += r1 == truth and r0 != truth
                c["reading newly wrong"] += r0 == truth and r1 != truth
                c["prediction wrong to right"] += before != actual and after == actual
                c["prediction right to wrong"] += before == actual and after != actual
                c["newly right reading, prediction already right"] += (
                    r1 == truth and r0 != truth and before == actual)
                c["newly right reading, prediction fixed"] += (
                    r1 == truth and r0 != truth and before != actual and after == actual)
    print(f"{name(reader)}, seed {seed}: " + ", ".join(f"{k} {v}" for k, v in c.items()))


class LoggedNlu(StateNlu):
    """``StateNlu`` that records each reading by the user turn's index (texts in order)."""

    def __init__(self, nlu: ExampleClassifier, expected: Table, reader: Reader,
                 log: dict[int, str], t: Transcript) -> None:
        super().__init__(nlu, expected, reader)
        self.log = log
        # the turns ``ModelReplayer._label`` reads, in the order teacher forcing opens them
        self.pending = [i for i, x in enumerate(t.turns) if x.speaker == "user" and x.text
                        and not (x.intent and x.intent != "custom")]

    def classify(self, text: str) -> tuple[str | None, float]:
        got = super().classify(text)
        for i in self.pending:
            if i not in self.log:
                self.log[i] = str(got[0])
                break
        return got


def show(what: str, c: Counter[str]) -> None:
    n = c["turns"]
    print(f"{what:16s} n={n} " + "  ".join(f"{k}: {v / n:.3f}" for k, v in c.items()
                                           if k != "turns"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("star", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--reading", action="store_true", help="the reading alone, no policy")
    ap.add_argument("--quick", action="store_true", help="only the readers of QUICK")
    ap.add_argument("--turns", action="store_true",
                    help="turn by turn: what restrict_any and prior 0.1 change (test time)")
    args = ap.parse_args()
    run: Callable[[], None] = ((lambda: reading(args.star)) if args.reading
                               else (lambda: summary(policies(args.star, args.seed, args.quick))))
    if args.turns:
        for r in (("restrict_any", 0.0), ("prior", 0.1)):
            turns(args.star, args.seed, r)
        return
    run()


if __name__ == "__main__":
    main()
