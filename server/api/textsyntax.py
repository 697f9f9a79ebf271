"""The text syntaxes: compile text to a document, format a document as text.

``syntax`` picks one: the dissertation's appendix A (the default) or DMS, the W3C Dialogue
Manager Script (its components as ``component "name" { … }`` blocks in the one text)."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Depends
from pydantic import BaseModel, ConfigDict, Field

from dmpl_core.dms import DoesNotFit, compile_dms, format_dms
from dmpl_core.errors import DmplError, TextSyntaxError, ValidationError
from dmpl_core.textsyntax import compile_text, format_document
from server._core import validate
from server.api._route import ApiRoute
from server.api._schemas import Out, errors
from server.api.policies import check_size
from server.deps import Svc, require_token
from server.errors import ApiError

router = APIRouter(prefix="/api", tags=["text syntax"],
                   dependencies=[Depends(require_token)], route_class=ApiRoute)


Syntax = Literal["appendix-a", "dms"]
_SYNTAX_HELP = "appendix-a (the dissertation's text syntax) or dms (the W3C Dialogue Manager Script)."


class CompileBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    text: str
    source: str = Field(default="<text>", max_length=500,
                        description="Named in error messages (e.g. the file name).")
    syntax: Syntax = Field(default="appendix-a", description=_SYNTAX_HELP)


class FormatBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    document: Any
    syntax: Syntax = Field(default="appendix-a", description=_SYNTAX_HELP)


class Compiled(Out):
    document: Any


class Formatted(Out):
    text: str


@router.post("/compile", response_model=Compiled, responses=errors(401, 413, 422))
def compile_(body: CompileBody, svc: Svc) -> dict[str, Any]:
    """Text → ``{"document"}``; a syntax error is 422 with its line and column."""
    size = len(body.text.encode())
    if size > svc.settings.max_document_bytes:
        raise ApiError(413, f"text is {size} bytes, over the limit of "
                       f"{svc.settings.max_document_bytes}", code="too_large", pointer="/text")
    try:
        if body.syntax == "dms":
            return {"document": compile_dms(body.text, body.source)}
        return {"document": compile_text(body.text, body.source)}
    except TextSyntaxError as exc:
        message = exc.message + (f" near {exc.text!r}" if exc.text else "")
        raise ApiError(422, message, errors=[{
            "pointer": "", "message": message, "line": exc.line, "column": exc.column,
            "code": "text_syntax"}]) from None


@router.post("/format", response_model=Formatted, responses=errors(401, 413, 422))
def format_(body: FormatBody, svc: Svc) -> dict[str, Any]:
    """A valid document → ``{"text"}`` that compiles back to it; otherwise 422 with
    pointers (validation errors, or the part that has no text form)."""
    check_size(svc, body.document)
    report = validate(body.document)
    if not report["valid"]:
        raise ApiError(422, "invalid document", errors=report["errors"])
    try:
        if body.syntax == "dms":
            return {"text": format_dms(body.document)}
        return {"text": format_document(body.document)}
    except DoesNotFit as exc:
        raise ApiError(422, f"does not fit DMS: {exc.reason}", errors=[{
            "pointer": exc.pointer, "message": exc.reason, "code": "not_dms"}]) from None
    except ValidationError as exc:
        raise ApiError(422, "no text form", errors=[i.to_json() for i in exc.issues]) from None
    except DmplError as exc:
        raise ApiError(422, str(exc), code="not_text_syntax") from None
