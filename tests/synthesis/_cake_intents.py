"""The cake vendor example's acts carry only text; its acts are given the intents of the
cake-vendor transcripts here (by the literal act expression), so that the metrics, which
compare intents, can score it."""

from __future__ import annotations

import json
from typing import Any

Q = "`"

OPTION_INTENTS = {"sponge": "answer.cake.flavor.sponge", "cheesecake": "answer.cake.flavor.cheesecake",
                  "layer": "answer.cake.flavor.layer", "cupcakes": "answer.cupcakes.flavor",
                  "cookies": "answer.cookies.flavor"}
READY_SUFFIX = {"sponge": ".sponge", "cheesecake": ".cheesecake", "layer": ".layer",
                "cupcakes": "", "cookies": ""}

FIXED = {
    "Okay, goodbye! Come back any time.": "greeting.bye",
    "Sure.": "acknowledgement",
    "No problem. What would you like instead?": "question.what.user-wants",
    "Hello again!": "greeting.hello",
    "Goodbye, take care!": "greeting.bye",
    "Hi there! Welcome to our bakery.": "greeting.hello",
    "What can I get for you today?": "question.what.user-wants",
    "Do you have any cavities?": "question.cavities",
    "And are you diabetic?": "question.diabetic",
    "Would that be alright?": "question.confirmation",
    "Which kind of cake would you like? We have sponge cakes, cheesecakes and layer cakes.":
        "question.cake.type",
    "As promised, it's sweetened with Xylitol.": "statement.xylitol",
    "Goodbye, and enjoy!": "greeting.bye",
}
OPTIONS = ["get", ["to_str", "type"], "option_intents"]


def _intent(expr: Any) -> Any:
    if isinstance(expr, str) and expr.startswith(Q):
        text = expr.strip(Q)
        if text in FIXED:
            return Q + FIXED[text] + Q
        if text == "Which flavor would you prefer?":
            return ["+", "`question.`", "product", "`.flavor`"]
        if text.startswith("Sorry, I didn't catch that."):
            return "`repair`"
        return "`answer.flavors`"  # the whole menu
    head = json.dumps(expr)
    if head == '["get", "`options`", "entry"]':
        return OPTIONS
    if "can't bake your" in head:
        return "`apology.sugarless`"
    if "isn't available" in head:
        return "`apology.flavor`"
    if "Lovely. Would you like" in head:
        return "`question.what.user-wants`"
    if "Xylitol instead" in head:
        return ["+", "`statement.`", "product", "`.sugarless`"]
    if "Here you go" in head:
        return ["+", "`statement.`", "product", "`.ready.`", "flavor",
                ["get", ["to_str", "type"], "ready_suffix"]]
    raise AssertionError(f"no intent for the act {head}")


def _walk(x: Any) -> Any:
    if isinstance(x, dict):
        out = {k: _walk(v) for k, v in x.items()}
        if "@act" in x:
            out["@act"] = {"`intent`": _intent(x["@act"]), "`text`": x["@act"]}
        return out
    if isinstance(x, list):
        return [_walk(v) for v in x]
    return x


def with_intents(doc: dict[str, Any]) -> dict[str, Any]:
    """The document with every act's payload ``{"intent", "text"}``."""
    out = dict(doc)
    out["main"] = _walk(doc["main"])
    out["fluents"] = {**doc["fluents"], "option_intents": OPTION_INTENTS,
                      "ready_suffix": READY_SUFFIX}
    return out
