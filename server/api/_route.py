"""The route class of every router: JSON bodies are read by ``server.bodies``."""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request, Response
from fastapi.routing import APIRoute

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
    optional field the handler left out stays out rather than becoming ``null``."""

    def __init__(self, path: str, endpoint: Callable[..., Any], **kwargs: Any) -> None:
        kwargs["response_model_exclude_unset"] = True
        super().__init__(path, endpoint, **kwargs)

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def route(request: Request) -> Response:
            return await handler(_Request(request.scope, request.receive, request._send))

        return route
