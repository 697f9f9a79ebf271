"""DMPL: the language, its planner and its learning — validator, resumable interpreter, NLU hook."""

from .errors import (
    DmplError,
    DmplRuntimeError,
    Issue,
    TextSyntaxError,
    TranscriptError,
    TranscriptProblem,
    ValidationError,
)
from .limits import Limits
from .nlu import ExampleClassifier, Nlu, normalize_text
from .program import Program, load_program
from .session import Session, SessionEnded, Turn
from .utility import utility_of
from .validation import ValidationReport, parse_json_text, validate

__all__ = [
    "DmplError",
    "DmplRuntimeError",
    "ExampleClassifier",
    "Issue",
    "Limits",
    "Nlu",
    "Program",
    "Session",
    "SessionEnded",
    "TextSyntaxError",
    "TranscriptError",
    "TranscriptProblem",
    "Turn",
    "ValidationError",
    "ValidationReport",
    "load_program",
    "normalize_text",
    "parse_json_text",
    "utility_of",
    "validate",
]
