"""Bearer-token authentication; generated tokens are stored only as hashes."""

from __future__ import annotations

import hashlib
import hmac
import secrets
import sys

from sqlalchemy import select

from server.db.engine import Database
from server.db.models import ApiToken


def hash_token(token: str) -> str:
    # Tokens are 256-bit random strings, so a plain SHA-256 is a sufficient hash.
    return hashlib.sha256(token.encode()).hexdigest()


class TokenCheck:
    """Knows the hashes of the accepted tokens."""

    def __init__(self, hashes: list[str]) -> None:
        self.hashes = hashes

    def accepts(self, authorization: str | None) -> bool:
        """Whether an ``Authorization`` header value carries an accepted bearer token."""
        if not authorization:
            return False
        scheme, _, token = authorization.partition(" ")
        return scheme.lower() == "bearer" and self.accepts_token(token.strip())

    def accepts_token(self, token: str) -> bool:
        if not token:
            return False
        digest = hash_token(token)
        return any(hmac.compare_digest(digest, h) for h in self.hashes)


def setup_tokens(db: Database, env_token: str | None, announce: bool = True) -> TokenCheck:
    """The accepted token: ``env_token`` if given, else the stored one, else a new one.

    A new token is printed once (stderr) and only its hash is stored.
    """
    if env_token:
        return TokenCheck([hash_token(env_token)])
    with db.write() as s, s.begin():
        hashes = list(s.scalars(select(ApiToken.token_hash)))
        if hashes:
            return TokenCheck(hashes)
        token = secrets.token_urlsafe(32)
        s.add(ApiToken(token_hash=hash_token(token)))
    if announce:
        print(
            "dmpl serve: generated API token (shown once, stored hashed):\n"
            f"  {token}\nsend it as 'Authorization: Bearer <token>' or set DMPL_API_TOKEN.",
            file=sys.stderr,
            flush=True,
        )
    return TokenCheck([hash_token(token)])
