"""A cap on the request head (request line and headers): 431, before it is all read.

uvicorn's httptools protocol (the one ``uvicorn[standard]`` runs) buffers a header of
any length: a 100 MB ``Authorization`` header was read in full, answered 401 after
6.8 s and added 283 MB to the peak memory. No ASGI middleware can help, since the app
sees a request only once its head is complete. So the protocol itself counts the bytes
of each request's head as they arrive and, past ``DMPL_MAX_HEADER_BYTES``, answers
``431 Request Header Fields Too Large`` in the API's error shape and closes the
connection, as a proxy with an 8–16 KiB limit would. When httptools is not installed
uvicorn's h11 protocol runs with the same number as h11's own limit (it answers 400).
"""

from __future__ import annotations

import json
from typing import Any

from server.settings import Settings

__all__ = ["uvicorn_options"]


def _response(limit: int) -> bytes:
    msg = f"the request's headers exceed the limit of {limit} bytes"
    body = json.dumps({"errors": [{"pointer": "", "message": msg,
                                   "code": "headers_too_large"}]}).encode()
    return (b"HTTP/1.1 431 Request Header Fields Too Large\r\n"
            b"content-type: application/json\r\n"
            b"content-length: " + str(len(body)).encode() + b"\r\n"
            b"connection: close\r\n\r\n" + body)


def _capped_httptools() -> type[Any] | None:
    try:
        from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol
    except ImportError:
        return None

    class HeaderCappedHttpTools(HttpToolsProtocol):
        """httptools, with the bytes of each request head counted before they are parsed."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self._head_limit: int = self.config.h11_max_incomplete_event_size or 16_384
            self._head_left: int | None = self._head_limit  # None: in a body

        def data_received(self, data: bytes) -> None:
            left = self._head_left
            if left is None or len(data) <= left:
                if left is not None:
                    self._head_left = left - len(data)
                super().data_received(data)
                return
            # Only the allowance goes to the parser: if the head ends within it, the rest
            # (a body) follows; if not, the head is too large.
            self._head_left = 0
            super().data_received(data[:left])
            if self.transport.is_closing():
                return
            if self._head_left is None:
                super().data_received(data[left:])
                return
            self.logger.warning("request head over %d bytes: answered 431", self._head_limit)
            self.transport.write(_response(self._head_limit))
            self.transport.close()

        def on_headers_complete(self) -> None:
            self._head_left = None
            super().on_headers_complete()

        def on_message_complete(self) -> None:
            super().on_message_complete()
            self._head_left = self._head_limit  # what comes next is the next request's head

    return HeaderCappedHttpTools


def uvicorn_options(settings: Settings) -> dict[str, Any]:
    """The keyword arguments of ``uvicorn.run`` that cap request heads."""
    options: dict[str, Any] = {"h11_max_incomplete_event_size": settings.max_header_bytes}
    protocol = _capped_httptools()
    if protocol is not None:
        options["http"] = protocol
    return options
