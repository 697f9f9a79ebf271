"""The greeter policy the chat benchmarks load: the dialogue shape of
``../shared/bench/greeter.json`` (greet, inform, affirm or deny, goodbye), so that the
benchmarks run without that folder."""

from __future__ import annotations

from typing import Any

GREETER: dict[str, Any] = {
    "dmpl": "1.0", "name": "anchor-greeter",
    "intents": {
        "greet": ["hi", "hello", "hey there", "good morning"],
        "inform": ["my name is Alice", "I'm Bob", "call me Carol", "I am Dave"],
        "affirm": ["yes", "sure"], "deny": ["no thanks", "nope"],
        "goodbye": ["bye", "goodbye", "see you later", "bye bye"],
    },
    "main": {"await": ["input"], "@fork": [
        {"if": ["input", "`greet`"], "@act": "`Hi! What is your name?`"},
        {"if": ["input", "`inform`"], "@act": "`Nice to meet you. Would you like the news?`"},
        {"if": ["input", "`affirm`"], "@act": "`Great, here it is.`"},
        {"if": ["input", "`deny`"], "@act": "`No problem.`"},
        {"if": ["input", "`goodbye`"], "@act": "`Goodbye!`"},
    ]},
}
