"""Programs (§1): a bare statement or a policy document, normalised into immutable statements."""

from __future__ import annotations

import copy
from typing import Any

from ._compile import Compiled, Expr, compile_expr, is_literal
from ._decisions import DecisionMemo
from ._metered import written_size
from ._scheme import NOT_CONSTANT, SchemeProblems, constant_value, is_expression, model_preferences
from ._validation_names import EFFECT_ORDER
from .errors import DmplError, DmplRuntimeError, Issue, ValidationError
from .nlu import DEFAULT_THRESHOLD, ExampleClassifier, embeddings_allowed
from .values import encode, freeze

EFFECTS = EFFECT_ORDER
ACT, SET, DEF, RUN, USE, POP, HOP, DO, FORK = range(9)
GREEDY, DEPTH, MCTS, RANDOM = range(4)
KIND_NAMES = dict(enumerate(EFFECTS))


def escape_pointer_token(token: str) -> str:
    return token.replace("~", "~0").replace("/", "~1")


class Stmt:
    """One compiled statement; ``pointer`` is its JSON Pointer, ``ident`` its identity (§1.2)."""

    __slots__ = (
        "args",
        "await_",
        "body",
        "children",
        "component",
        "depth",
        "expr",
        "hop",
        "ident",
        "idle",
        "if_",
        "imports",
        "kind",
        "mcts",
        "model",
        "once",
        "pointer",
        "scheme",
        "scheme_expr",
        "set_name",
        "sid",
        "source",
        "val",
    )

    def __init__(self, sid: int, pointer: str, source: dict[str, Any]) -> None:
        self.sid = sid
        self.pointer = pointer
        self.source = source
        self.ident: str = source["id"] if isinstance(source.get("id"), str) else pointer
        self.kind = -1
        self.if_: Expr | None = None
        self.await_: Expr | None = None
        self.once = source.get("once") is True
        self.expr: Expr = _null
        self.val: Expr = _null
        self.args: Expr | None = None
        self.imports: Expr | None = None
        self.body: Stmt | None = None
        self.children: list[Stmt] = []
        self.hop = 0
        self.scheme = GREEDY
        self.depth = 1
        self.mcts: dict[str, Any] = {}
        self.idle = True  # §10.1: no branch worth doing → do nothing (False: run the best)
        self.model: list[UtilityRule] | None = None  # §10.1: the fork's own learned utility
        self.scheme_expr: Expr | None = None  # §10.1: a scheme evaluated when the fork is reached
        self.component: str | None = None  # a literal @run/@use target
        self.set_name: str | None = None  # a literal @set name: the common, fast case

    def __repr__(self) -> str:
        return f"<{KIND_NAMES.get(self.kind, '?')} at {self.pointer or '/'}>"


def _onces(s: Stmt) -> list[str]:
    """The identities of the once statements under ``s`` (operator bodies included)."""
    out: list[str] = []
    todo = [s]
    while todo:
        t = todo.pop()
        if t.once:
            out.append(t.ident)
        todo.extend(t.children)
        if t.body is not None:
            todo.append(t.body)
    return out


def _null(m: Any) -> Any:
    return None


class UtilityRule:
    """A rule of §6.1: a conditional reward or a piecewise-linear fluent potential."""

    __slots__ = ("cond", "fluent", "label", "pointer", "points", "reward")

    def __init__(self, pointer: str, source: dict[str, Any]) -> None:
        self.pointer = pointer
        self.label = _rule_label(source)
        self.cond: Expr | None = compile_expr(source["if"], f"{pointer}/if").fn if "if" in source else None
        self.reward: Expr | None = (
            compile_expr(source["reward"], f"{pointer}/reward").fn if "reward" in source else None
        )
        self.fluent: str | None = source.get("fluent")
        self.points: list[tuple[float, float]] = [
            (float(x), float(u)) for x, u in source.get("points", [])
        ]


def _rule_label(source: dict[str, Any]) -> str:
    """How explanations name a utility rule: its note, its fluent, or its condition in words."""
    if isinstance(source.get("note"), str) and source["note"]:
        return str(source["note"])
    if isinstance(source.get("fluent"), str):
        return str(source["fluent"])
    if "if" not in source:
        return "always"
    text = _in_words(source["if"])
    return text if len(text) <= 60 else text[:59] + "…"


_COMPARISONS = {"==": "=", "!=": "≠", "<": "<", "<=": "≤", ">": ">", ">=": "≥"}


def _in_words(e: Any) -> str:
    """A short reading of a condition: ``["!=", "cavities", null]`` → ``cavities is known``."""
    import json

    if isinstance(e, str):
        return f"“{e[1:-1]}”" if is_literal(e) else e
    if isinstance(e, list) and e and isinstance(e[0], str):
        op, args = e[0], e[1:]
        if op in ("!=", "==") and len(args) == 2 and None in args:
            subject = _in_words(args[0] if args[1] is None else args[1])
            return f"{subject} is {'known' if op == '!=' else 'unknown'}"
        if op in _COMPARISONS and len(args) == 2:
            return f"{_in_words(args[0])} {_COMPARISONS[op]} {_in_words(args[1])}"
        if op in ("&&", "||") and args:
            return f" {'and' if op == '&&' else 'or'} ".join(_in_words(a) for a in args)
        if op == "|" and len(args) == 2:
            return f"{_in_words(args[0])} divides {_in_words(args[1])}"
        if op == "!" and len(args) == 1:
            return f"not {_in_words(args[0])}"
        if op == "get" and len(args) == 2:
            return f"{_in_words(args[1])}’s {_in_words(args[0]).strip('“”')}"
    return json.dumps(e, ensure_ascii=False, separators=(",", ":"))


class Program:
    """An immutable, compiled DMPL program."""

    def __init__(self, document: dict[str, Any], bare: bool) -> None:
        self.document = document
        self.bare = bare
        self.stmts: list[Stmt] = []
        self.by_pointer: dict[str, Stmt] = {}
        self.fluents: dict[str, Any] = dict(document.get("fluents") or {})
        self._fluents_json: dict[str, Any] = {}
        self._fluent_sizes: dict[str, int] = {}
        self._fluent_keys: dict[str, Any] = {}
        self.intents: dict[str, list[str]] = dict(document.get("intents") or {})
        self.nlu_threshold: float = nlu_threshold(document)
        self.components: dict[str, Stmt] = {}
        self._models: dict[Any, list[UtilityRule]] = {}
        self._variants: dict[Any, Stmt] = {}
        self.decisions = DecisionMemo()  # real planning decisions, shared by its sessions
        for name, body in (document.get("components") or {}).items():
            self.components[name] = self._stmt(body, "/components/" + escape_pointer_token(name))
        self.main = self._stmt(document["main"], "" if bare else "/main")
        # §10.5: the identities of each component's once statements (a run's own once-set)
        self.component_onces: dict[str, frozenset[str]] = {
            name: frozenset(_onces(root)) for name, root in self.components.items()
        }
        self.utility = [
            UtilityRule(f"/utility/{i}", r) for i, r in enumerate(document.get("utility") or [])
        ]
        self.learned: Any = None
        if document.get("preferences"):
            self._learn_from_preferences(document["preferences"])
        self.has_utility = bool(self.utility)
        # depth 0 and schemes computed at run time may pick at random too (§10.1)
        self.uses_random = self._uses_random(document) or any(
            s.kind == FORK and (s.scheme == RANDOM or s.scheme_expr is not None) for s in self.stmts)
        self._classifier: Any = None

    def _learn_from_preferences(self, preferences: list[Any]) -> None:
        """§6.1/§6.4: the learned utility adds to the written rules (on top of them, so rules
        that already order the preferences leave nothing to learn)."""
        from .learning import learn_utility
        from .utility import utility_of

        explicit = bool(self.utility)
        self.has_utility = explicit

        def base(situation: Any) -> float:
            return (utility_of(self, situation) or 0.0) if explicit else 0.0

        self.learned = learn_utility(preferences, base_utility=base if explicit else None, seed=0)
        self.utility = self.utility + [
            UtilityRule("/preferences", rule) for rule in self.learned.rules
        ]

    @staticmethod
    def _uses_random(doc: Any) -> bool:
        stack = [doc]
        while stack:
            v = stack.pop()
            if isinstance(v, str):
                if v in ("pick", "shuffle", "`pick`", "`shuffle`"):
                    return True
            elif isinstance(v, dict):
                if "random" in v or "mcts" in v:
                    return True
                stack.extend(v.values())
                stack.extend(v.keys())
            elif isinstance(v, list):
                stack.extend(v)
        return False

    # -- compilation ---------------------------------------------------------------------------

    def _stmt(self, src: Any, pointer: str) -> Stmt:
        if not isinstance(src, dict):
            raise DmplError(f"not a statement at {pointer}")
        s = Stmt(len(self.stmts), pointer, src)
        self.stmts.append(s)
        self.by_pointer[pointer] = s
        if s.ident != pointer:
            self.by_pointer.setdefault(s.ident, s)
        if "if" in src:
            s.if_ = compile_expr(src["if"], f"{pointer}/if").fn
        if "await" in src:
            s.await_ = compile_expr(src["await"], f"{pointer}/await").fn
        effect = next(k for k in EFFECTS if k in src)
        s.kind = EFFECTS.index(effect)
        value = src[effect]
        here = f"{pointer}/{effect}"
        if s.kind in (ACT, POP):
            s.expr = compile_expr(value, here).fn
        elif s.kind == SET:
            s.expr = compile_expr(value, here).fn
            if isinstance(value, str) and is_literal(value):
                s.set_name = value[1:-1]
            s.val = compile_expr(src["val"], f"{pointer}/val").fn
        elif s.kind == DEF:
            s.expr = compile_expr(value, here).fn
            s.body = self._stmt(src["val"], f"{pointer}/val")
        elif s.kind in (RUN, USE):
            target: Compiled = compile_expr(value, here)
            s.expr = target.fn
            if isinstance(value, str) and is_literal(value):
                s.component = value[1:-1]
            if s.kind == RUN and "args" in src:
                s.args = compile_expr(src["args"], f"{pointer}/args").fn
            if s.kind == USE and "import" in src:
                s.imports = compile_expr(src["import"], f"{pointer}/import").fn
        elif s.kind == HOP:
            s.hop = int(value)
        elif s.kind in (DO, FORK):
            s.children = [self._stmt(c, f"{here}/{i}") for i, c in enumerate(value)]
            if s.kind == FORK:
                self._scheme(s, src.get("scheme"))
        return s

    def _scheme(self, s: Stmt, scheme: Any) -> None:
        """§6.2, §10.1: the plain object, or an expression (constant: compiled now)."""
        if scheme is None:
            return
        if is_expression(scheme):
            value = constant_value(scheme)
            if value is NOT_CONSTANT:
                s.scheme_expr = compile_expr(scheme).fn
                s.idle = False
                return
            self._apply_scheme(s, value, expression=True)
        else:
            self._apply_scheme(s, scheme, expression=False)

    def _apply_scheme(self, s: Stmt, scheme: dict[str, Any], expression: bool) -> None:
        s.idle = bool(scheme.get("idle", not expression))
        if not scheme or scheme.get("greedy"):
            s.scheme = GREEDY
        elif "depth" in scheme:
            s.depth = int(scheme["depth"])
            s.scheme = DEPTH if s.depth > 0 else RANDOM  # §10.1: depth 0 picks at random
            if scheme.get("model") and s.depth > 0:
                s.model = self._model_rules(scheme["model"], f"{s.pointer}/scheme")
        elif "mcts" in scheme:
            s.scheme = MCTS
            s.mcts = dict(scheme["mcts"])
            s.depth = int(s.mcts.get("depth", 3))
        elif scheme.get("random"):
            s.scheme = RANDOM

    def _model_rules(self, model: list[Any], pointer: str) -> list[UtilityRule]:
        """§10.1/§6.4: the utility learned from a fork's preference pairs (learned once per
        distinct model: a scheme evaluated at run time may give the same one every pass)."""
        from .learning import learn_utility
        from .values import freeze

        key = freeze(model)
        rules = self._models.get(key)
        if rules is None:
            learned = learn_utility(model_preferences(model), seed=0)
            rules = [UtilityRule(pointer, rule) for rule in learned.rules]
            self._models[key] = rules
        return rules

    def scheme_at_run_time(self, s: Stmt, value: Any) -> Stmt:
        """§10.1: the fork ``s`` as the value of its scheme expression makes it (a copy of the
        statement with that scheme; same pointer and identity). A bad value is a type_error."""
        from ._validation_scheme import check_scheme
        from .values import freeze

        try:
            key = (s.sid, freeze(value))
        except (TypeError, DmplRuntimeError):
            key = None
        cached = self._variants.get(key) if key is not None else None
        if cached is not None:
            return cached
        problems = SchemeProblems()
        check_scheme(problems, value, f"{s.pointer}/scheme")
        if problems.messages:
            raise DmplRuntimeError("type_error", "the fork's scheme: " + problems.messages[0])
        variant = copy.copy(s)
        variant.scheme_expr = None
        variant.model = None
        variant.scheme = GREEDY
        try:
            self._apply_scheme(variant, value, expression=True)
        except DmplError as e:
            raise DmplRuntimeError("type_error", f"the fork's scheme: {e}") from e
        if key is not None:
            if len(self._variants) >= 256:  # computed schemes that keep changing: stay small
                self._variants.clear()
            self._variants[key] = variant
        return variant

    # -- lookups -------------------------------------------------------------------------------

    def fluent_json(self, name: str) -> Any:
        """Fluent ``name``'s initial value as a session state writes it (``values.encode``),
        encoded once for every session of the program that still holds it (a menu, say)."""
        found = self._fluents_json.get(name)
        if found is None:
            found = self._fluents_json[name] = encode(self.fluents[name])
        return found

    def fluent_size(self, name: str) -> int:
        """Fluent ``name``'s initial value's written size, as a session state's check counts a
        variable's value (``_metered.written_size``), measured once for every session of the
        program that still holds it: a new session's first check walked its menu again."""
        found = self._fluent_sizes.get(name)
        if found is None:
            total = 0

            def add(n: int) -> None:
                nonlocal total
                total += n

            written_size(self.fluents[name], add, closures=True, depth=2)
            found = self._fluent_sizes[name] = total
        return found

    def fluent_key(self, name: str) -> Any:
        """``values.freeze`` of fluent ``name``'s initial value, frozen once for every session
        of the program that still holds it (``_frozen``)."""
        found = self._fluent_keys.get(name)
        if found is None:
            found = self._fluent_keys[name] = freeze(self.fluents[name])
        return found

    def stmt_at(self, pointer: str) -> Stmt:
        try:
            return self.by_pointer[pointer]
        except KeyError:
            raise DmplError(f"no statement at {pointer!r} in this program") from None

    @property
    def classifier(self) -> Any:
        """The default NLU (§7), built on first use from the document's ``intents`` with its
        ``nlu.threshold`` (0.3 when the document has none)."""
        if self._classifier is None:
            weight = nlu_embedding_weight(self.document)
            if weight > 0.0 and not embeddings_allowed():
                weight = 0.0
            settings = self.document.get("nlu") if isinstance(self.document, dict) else None
            blend = {k: float(settings[k]) for k in ("char_weight", "nearest_weight")
                     if isinstance(settings, dict) and k in settings}
            self._classifier = ExampleClassifier(self.intents, self.nlu_threshold, weight, **blend)
        return self._classifier


def nlu_threshold(document: Any) -> float:
    """The default classifier's threshold a document sets (``"nlu": {"threshold": t}``), or
    the default 0.3. The document is assumed valid (``load_program`` checks it)."""
    settings = document.get("nlu") if isinstance(document, dict) else None
    if isinstance(settings, dict) and "threshold" in settings:
        return float(settings["threshold"])
    return DEFAULT_THRESHOLD


def nlu_embedding_weight(document: Any) -> float:
    """The embedding channel's share a document asks for (``"nlu": {"embedding": w}``), or 0."""
    settings = document.get("nlu") if isinstance(document, dict) else None
    if isinstance(settings, dict) and "embedding" in settings:
        return float(settings["embedding"])
    return 0.0


def _check(doc: Any) -> list[Issue]:
    try:
        from .validation import validate
    except ImportError:  # pragma: no cover - only while the validator is being written
        return []
    return list(validate(doc).errors)


def load_program(doc: Any) -> Program:
    """Validate and compile a bare statement or a policy document; raises ``ValidationError``."""
    errors = _check(doc)
    if errors:
        raise ValidationError(errors)
    if isinstance(doc, dict) and "dmpl" in doc:
        document = copy.deepcopy(doc)
        bare = False
    else:
        document = {"dmpl": "1.0", "main": copy.deepcopy(doc)}
        bare = True
    try:
        return Program(document, bare)
    except (DmplError, KeyError, TypeError, ValueError, StopIteration, RecursionError) as e:
        raise ValidationError([Issue("", f"This program cannot be compiled: {e}")]) from e

