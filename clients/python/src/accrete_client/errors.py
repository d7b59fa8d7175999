"""The one exception the client raises for an answer of the server that is not a success."""

from __future__ import annotations

from typing import Optional


class AccreteError(Exception):
    """The server refused or failed a request.

    ``status`` is the HTTP status, ``code`` the server's error code (``invalid_request``,
    ``not_found``, ``unauthorized``, ...), ``field`` the offending field of the request as the
    server names it (a JSON path such as ``axes[0].values[1]``, a query parameter, or a
    header), or ``None``; ``message`` is the server's explanation.
    """

    def __init__(self, status: int, code: str, message: str, field: Optional[str] = None):
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        where = f" [field {field}]" if field else ""
        super().__init__(f"HTTP {status} {code}{where}: {message}")
