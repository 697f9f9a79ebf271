"""Bearer-token authentication; generated tokens are stored only as hashes."""

from __future__ import annotations

import hashlib
import hmac
import re
import secrets
import sys

from sqlalchemy import select

from server.db.engine import Database
from server.db.models import ApiToken


def hash_token(token: str) -> str:
    # Tokens are 256-bit random strings, so a plain SHA-256 is a sufficient hash.
    return hashlib.sha256(token.encode()).hexdigest()


class TokenCheck:
    """Knows the hashes of the accepted tokens, and the display names some of them carry."""

    def __init__(self, hashes: list[str], names: dict[str, str] | None = None) -> None:
        self.hashes = hashes
        self.names = dict(names or {})  # token hash → display name
        # Header values already accepted: a chat backend sends the same one with every
        # message, and hashing it each time was ≈ 4% of the channel's turn. Only accepted
        # values are kept, so a caller cannot grow this; a spelling of a valid token is
        # at most a handful of entries.
        self._accepted: set[str] = set()

    def accepts(self, authorization: str | None) -> bool:
        """Whether an ``Authorization`` header value carries an accepted bearer token."""
        if not authorization:
            return False
        if authorization in self._accepted:
            return True
        scheme, _, token = authorization.partition(" ")
        ok = scheme.lower() == "bearer" and self.accepts_token(token.strip())
        if ok and len(self._accepted) < 64:
            self._accepted.add(authorization)
        return ok

    def accepts_token(self, token: str) -> bool:
        if not token:
            return False
        digest = hash_token(token)
        return any(hmac.compare_digest(digest, h) for h in self.hashes)

    def name_of(self, token: str) -> str | None:
        """The display name an accepted ``token`` carries, or ``None``."""
        return self.names.get(hash_token(token)) if token else None


def named_tokens(spec: str | None) -> dict[str, str]:
    """``'Ana:t1, Bo:t2'`` (commas or new lines) → ``{"t1": "Ana", "t2": "Bo"}``.

    The token is what follows the last colon, so a name may hold colons; raises
    :class:`ValueError` naming the entry that has no name or no token.
    """
    out: dict[str, str] = {}
    for n, entry in enumerate(re.split(r"[,\n]", spec or ""), start=1):
        entry = entry.strip()
        if not entry:
            continue
        name, colon, token = entry.rpartition(":")
        if not colon or not name.strip() or not token.strip():
            raise ValueError(f"DMPL_API_TOKENS entry {n} must be 'name:token', "
                             f"not {entry[:20]!r}{'…' if len(entry) > 20 else ''}")
        out[token.strip()] = name.strip()[:200]
    return out


def setup_tokens(db: Database, env_token: str | None, announce: bool = True,
                 named: str | None = None) -> TokenCheck:
    """The accepted tokens: ``env_token`` if given, else the stored one, else a new one;
    and the ``named`` ones (``DMPL_API_TOKENS``), whose saves carry their names.

    A new token is printed once (stderr) and only its hash is stored.
    """
    names = {hash_token(t): n for t, n in named_tokens(named).items()}
    return TokenCheck([*_base_tokens(db, env_token, announce), *names], names)


def _base_tokens(db: Database, env_token: str | None, announce: bool) -> list[str]:
    if env_token:
        return [hash_token(env_token)]
    with db.write() as s, s.begin():
        hashes = list(s.scalars(select(ApiToken.token_hash)))
        if hashes:
            return hashes
        token = secrets.token_urlsafe(32)
        s.add(ApiToken(token_hash=hash_token(token)))
    if announce:
        print(
            "dmpl serve: generated API token (shown once, stored hashed):\n"
            f"  {token}\nsend it as 'Authorization: Bearer <token>' or set DMPL_API_TOKEN.",
            file=sys.stderr,
            flush=True,
        )
    return [hash_token(token)]
