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
        printed in the URL to open, and every request without it is refused.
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

    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(24)
    app = create_app(token=token, host=host)
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{port}/" + (f"?token={token}" if token else "")
    echo(f"geardyn explorer: {url}")
    if token:
        echo("(bound beyond this machine: every request needs the token in that URL)")
    echo("Ctrl-C to stop.")
    if open_browser:
        threading.Timer(1.0, webbrowser.open, args=(url,)).start()
    uvicorn.run(app, host=host, port=port, log_level="warning")
