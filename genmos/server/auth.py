"""Who may call the GenMOS server, and who a call is: TLS credentials, bearer tokens, principals.

- :func:`server_credentials` turns ``--tls-cert/--tls-key [--tls-client-ca]`` into gRPC server
  credentials (with a client CA, mutual TLS: a client without a certificate signed by it fails
  the handshake).
- :class:`TokenInterceptor` (``--token-file``) refuses every call whose metadata lacks
  ``authorization: Bearer <token>`` with one of the file's tokens (UNAUTHENTICATED), compared in
  constant time. Health checks stay open: a load balancer has no token.
- :func:`principal` names the credential of a call: its token (when the server checks tokens),
  else its client certificate (mutual TLS), else "" (anyone). A session belongs to the
  principal that created it (:mod:`genmos.server.sessions`).

Principals are digests, never the secret itself, so they can appear in logs and messages.
"""

from __future__ import annotations

import hashlib
import hmac
from collections.abc import Sequence
from pathlib import Path

import grpc

OPEN_METHODS = ("/grpc.health.v1.Health/",)
MIN_TOKEN_CHARS = 16


def load_tokens(path: str | Path) -> list[str]:
    """The tokens of a token file: one per line; blank lines and ``#`` comments are skipped."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"--token-file {path}: cannot read it ({exc})") from None
    tokens = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not tokens:
        raise ValueError(f"--token-file {path}: no token in it (one token per line)")
    for n, token in enumerate(tokens, 1):
        if len(token) < MIN_TOKEN_CHARS or any(c.isspace() for c in token):
            raise ValueError(
                f"--token-file {path}: token {n} is shorter than {MIN_TOKEN_CHARS} characters or "
                "has spaces (make one with: python -c 'import secrets; print(secrets.token_urlsafe())')"
            )
    return tokens


def _read(path: str | Path, what: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise ValueError(f"{what} {path}: cannot read it ({exc.strerror})") from None


def server_credentials(
    cert: str | Path, key: str | Path, client_ca: str | Path | None = None
) -> grpc.ServerCredentials:
    """TLS with this certificate chain and key; with ``client_ca``, clients must present a
    certificate it signed (mutual TLS)."""
    chain = _read(cert, "--tls-cert")
    pair = (_read(key, "--tls-key"), chain)
    ca = None if client_ca is None else _read(client_ca, "--tls-client-ca")
    return grpc.ssl_server_credentials(
        [pair], root_certificates=ca, require_client_auth=ca is not None
    )


def bearer_token(metadata: Sequence[tuple[str, str | bytes]] | None) -> str | None:
    """The token of an ``authorization: Bearer <token>`` metadata entry, if any."""
    for key, value in metadata or ():
        if key == "authorization":
            text = value.decode("utf-8", "replace") if isinstance(value, bytes) else value
            scheme, _, token = text.partition(" ")
            if scheme.lower() == "bearer" and token.strip():
                return token.strip()
    return None


def _digest(kind: str, secret: bytes) -> str:
    return f"{kind}:{hashlib.sha256(secret).hexdigest()[:16]}"


def principal(context: grpc.ServicerContext | None, tokens_checked: bool) -> str:
    """The name of the credential behind a call ("" without token or client certificate)."""
    if context is None:
        return ""
    if tokens_checked:
        token = bearer_token(context.invocation_metadata())
        if token:
            return _digest("token", token.encode())
    auth = context.auth_context() or {}
    certs = auth.get("x509_pem_cert")
    if certs:
        return _digest("cert", certs[0])
    return ""


def _refusal(handler: grpc.RpcMethodHandler, code: grpc.StatusCode, message: str):
    def refuse(request, context):
        context.abort(code, message)

    if handler.unary_unary is not None:
        make = grpc.unary_unary_rpc_method_handler
    elif handler.unary_stream is not None:
        make = grpc.unary_stream_rpc_method_handler
    elif handler.stream_unary is not None:
        make = grpc.stream_unary_rpc_method_handler
    else:
        make = grpc.stream_stream_rpc_method_handler
    return make(
        refuse,
        request_deserializer=handler.request_deserializer,
        response_serializer=handler.response_serializer,
    )


class TokenInterceptor(grpc.ServerInterceptor):
    """Refuse calls without a known bearer token (UNAUTHENTICATED); health checks stay open."""

    def __init__(self, tokens: Sequence[str]):
        if not tokens:
            raise ValueError("TokenInterceptor: needs at least one token")
        self._tokens = [t.encode() for t in tokens]

    def accepts(self, token: str | None) -> bool:
        given = (token or "").encode()
        ok = False
        for known in self._tokens:  # every one compared: the time does not tell which matched
            ok |= hmac.compare_digest(given, known)
        return ok and bool(given)

    def intercept_service(self, continuation, handler_call_details):
        handler = continuation(handler_call_details)
        if handler is None or handler_call_details.method.startswith(OPEN_METHODS):
            return handler
        token = bearer_token(handler_call_details.invocation_metadata)
        if self.accepts(token):
            return handler
        why = "no" if token is None else "an unknown"
        return _refusal(
            handler,
            grpc.StatusCode.UNAUTHENTICATED,
            f"{why} bearer token: send metadata 'authorization: Bearer <token>' with a token "
            "of the server's --token-file (genmos client: --token-file)",
        )
