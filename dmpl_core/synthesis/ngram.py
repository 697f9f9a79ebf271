"""The dissertation's N-gram baseline (N = 4) over system intents, a token per user
turn and event intents; deterministic (most frequent continuation, with back-off)."""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence

from dmpl_core.synthesis.transcripts import Transcript, Turn

USER = "<user>"
UNLABELLED_SYSTEM = "<system>"
START, END = "<s>", "</s>"
MAX_RUN = 10  # free run: at most this many acts in a row before waiting for input


def token(turn: Turn) -> str:
    """The token a turn contributes to the model."""
    if turn.speaker == "user":
        return USER
    if turn.speaker == "event":
        return f"event:{turn.intent or ''}"
    return turn.intent if turn.labelled and turn.intent else UNLABELLED_SYSTEM


def is_act(tok: str) -> bool:
    """True for a labelled system intent token."""
    return tok not in (USER, UNLABELLED_SYSTEM, START, END) and not tok.startswith("event:")


class NGramModel:
    """Counts of every 1..n-gram of the training token sequences."""

    def __init__(self, transcripts: Iterable[Transcript], n: int = 4) -> None:
        self.n = n
        self.counts: dict[tuple[str, ...], Counter[str]] = defaultdict(Counter)
        self.unigram: Counter[str] = Counter()
        for t in transcripts:
            seq = [START] * (n - 1) + [token(x) for x in t.turns] + [END]
            for i in range(n - 1, len(seq)):
                self.unigram[seq[i]] += 1
                for k in range(n):
                    self.counts[tuple(seq[i - k : i])][seq[i]] += 1

    def _best(self, history: Sequence[str], acts_only: bool) -> str | None:
        padded = [START] * (self.n - 1) + list(history)
        for k in range(self.n - 1, -1, -1):
            ctx = tuple(padded[len(padded) - k :]) if k else ()
            options = self.counts.get(ctx)
            if not options:
                continue
            cands = [(c, self.unigram[w], w) for w, c in options.items() if not acts_only or is_act(w)]
            if cands:
                # most frequent; ties: more frequent overall, then alphabetical (deterministic)
                return min(cands, key=lambda x: (-x[0], -x[1], x[2]))[2]
        return None

    def predict_act(self, history: Sequence[str]) -> str | None:
        """The most likely next system intent after ``history`` (tokens)."""
        return self._best(history, acts_only=True)

    def predict_token(self, history: Sequence[str]) -> str | None:
        """The most likely next token of any kind."""
        return self._best(history, acts_only=False)


class NGramReplayer:
    """The baseline as a replayer for ``evaluate``."""

    def __init__(self, model: NGramModel) -> None:
        self.model = model

    def teacher_forced(self, t: Transcript) -> list[tuple[int, str | None, str]]:
        out: list[tuple[int, str | None, str]] = []
        history: list[str] = []
        for i, turn in enumerate(t.turns):
            if turn.speaker == "system" and turn.labelled and turn.intent:
                out.append((i, self.model.predict_act(history), turn.intent))
            history.append(token(turn))
        return out

    def free_run(self, t: Transcript) -> list[str | None]:
        history: list[str] = []
        emitted: list[str | None] = []

        def run() -> None:
            for _ in range(MAX_RUN):
                nxt = self.model.predict_token(history)
                if nxt is None or not is_act(nxt):
                    return
                emitted.append(nxt)
                history.append(nxt)

        run()
        for turn in t.turns:
            if turn.speaker != "system":
                history.append(token(turn))
                run()
        return emitted
