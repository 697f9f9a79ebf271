"""The route class of every router: JSON bodies are read by ``server.bodies``, and a chat
turn's endpoint may read its own parameters first (``server.api._hot``)."""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request, Response
from fastapi.routing import APIRoute

from server.api._hot import HotCall, fast_reader
from server.bodies import parse_json


class _Request(Request):
    async def json(self) -> Any:
        if not hasattr(self, "_json"):
            self._json = parse_json(await self.body())
        return self._json


class ApiRoute(APIRoute):
    """An ``APIRoute`` whose request's ``json()`` is ``parse_json``: FastAPI reads every JSON
    body through it, so malformed, too deep or unkeepable bodies are all the one 422.

    Responses are their model's fields as the handler gave them (``exclude_unset``): an
    optional field the handler left out stays out rather than becoming ``null``.

    An endpoint marked with ``server.api._hot.fast`` is tried through its fast reading
    first; what that reading leaves goes to the endpoint as FastAPI reads it."""

    def __init__(self, path: str, endpoint: Callable[..., Any], **kwargs: Any) -> None:
        kwargs["response_model_exclude_unset"] = True
        super().__init__(path, endpoint, **kwargs)

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()
        reader = fast_reader(self.endpoint)

        async def route(request: Request) -> Response:
            declared = _Request(request.scope, request.receive, request._send)
            if reader is not None:
                body = await request.body()
                response = await reader(HotCall(request.scope, body))
                if response is not None:
                    return response
                declared._body = body
            return await handler(declared)

        return route
