"""``geardyn serve``: a browser explorer of the model, served by geardyn itself.

Pick a preset or edit the system (dimensionless or SI), run a frequency sweep and watch it
fill in, click a point to see its time history, phase plane, Poincare map, spectrum,
contact regime, Lyapunov exponent and class, draw bifurcation diagrams and regime maps,
and download what is on screen. Everything runs offline from the installed package
(``pip install "geardyn[web]"``): the server is Starlette on uvicorn, the page is plain
JavaScript with the Plotly.js that the ``plotly`` package ships. The page uses a JSON API
that scripts can use too (:mod:`geardyn.web.app`).
"""

from __future__ import annotations

import secrets

__all__ = ["create_app", "serve", "is_loopback"]


def is_loopback(host: str) -> bool:
    """Whether ``host`` is this machine only (no token needed there)."""
    from .app import LOOPBACK

    return host in LOOPBACK


def create_app(**kw):
    """The explorer's ASGI application (see :func:`geardyn.web.app.create_app`)."""
    from .app import create_app as make

    return make(**kw)


def serve(host: str = "127.0.0.1", port: int = 8765, open_browser: bool = False,
          token: str | None = None, echo=print) -> None:  # fmt: skip
    """Serve the explorer until Ctrl-C.

    Parameters
    ----------
    host : str
        Address to bind; anything but loopback gets a token (``token``, or a random one),
        printed in the URL to open, and every request without it is refused. Bound to all
        interfaces (``0.0.0.0``, ``::``), the URL printed is the loopback one (a browser
        cannot open ``http://0.0.0.0:...``), with a second line naming this machine's host
        name for other machines.
    port : int
    open_browser : bool
        Open the page in the default browser once the server is up.
    token : str, optional
        The token to require (default: a random one for non-loopback hosts, none on
        loopback).
    echo : callable
        Where the start-up lines go.
    """
    import threading
    import webbrowser

    import uvicorn

    _check_bind(host, port)  # a taken port: one clear error before anything starts
    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(24)
    app = create_app(token=token, host=host)
    query = f"?token={token}" if token else ""
    url = f"http://{_url_host(host)}:{port}/{query}"
    echo(f"geardyn explorer: {url}")
    if host in ANY_HOST:
        # a browser cannot open http://0.0.0.0:...; the loopback URL above works here, the
        # machine's name from elsewhere
        import socket

        echo(f"(listening on all interfaces ({host}): from another machine open "
             f"http://{_url_host(socket.gethostname())}:{port}/{query} or this machine's "
             "address; every request needs the token)")  # fmt: skip
    elif token:
        echo("(bound beyond this machine: every request needs the token in that URL)")
    echo("Ctrl-C to stop.")
    if open_browser:
        threading.Timer(1.0, webbrowser.open, args=(url,)).start()
    uvicorn.run(app, host=host, port=port, log_level="warning")


#: bind addresses that mean every interface (no browser can open them as a URL)
ANY_HOST = ("0.0.0.0", "::", "[::]")


def _url_host(host: str) -> str:
    """The host part of a URL a browser can open for a server bound to ``host``: loopback
    for an all-interfaces address, brackets around an IPv6 address."""
    if host in ANY_HOST:
        return "127.0.0.1" if host == "0.0.0.0" else "[::1]"
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def _check_bind(host: str, port: int) -> None:
    """Raise OSError if ``host:port`` cannot be bound (in use, no such address)."""
    import socket

    infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    family, _, _, _, addr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(addr)
