"""``geardyn serve``: start the browser explorer (:mod:`geardyn.web`).

``geardyn serve [--host 127.0.0.1] [--port 8765] [--open]`` serves the page and its JSON API
until Ctrl-C (status 0). It needs the ``web`` extra (``pip install "geardyn[web]"``). Bound
to any host but loopback it prints a URL with a token and refuses every request without it;
bound to all interfaces (``--host 0.0.0.0``) that URL is the loopback one, and a second line
says it listens on all interfaces and gives the host name to use from other machines.

The web layer sits above this one (DESIGN.md: imports point downwards only), so this module
does not import it: the command loads ``geardyn.web`` by name when it runs, as a console
script names its entry point.
"""

from __future__ import annotations

import importlib

import click

from . import CliError

__all__ = ["serve_cmd"]


@click.command("serve")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to bind. Anything but loopback needs the printed token.")
@click.option("--port", type=click.IntRange(1, 65535), default=8765, show_default=True,
              help="TCP port.")
@click.option("--open", "open_browser", is_flag=True, help="Open the page in a browser.")
def serve_cmd(host, port, open_browser) -> None:
    """Serve the browser explorer: sweeps, orbits, Poincare maps, regime maps.

    Example: geardyn serve --open
    """
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as e:
        raise CliError(f"the explorer needs the web extra ({e.name} is missing): "
                       "pip install 'geardyn[web]'") from None
    if not host.strip() or any(c.isspace() for c in host):
        raise CliError(f"--host must be a host name or address (got {host!r}).")
    web = importlib.import_module("geardyn.web")  # (the layer above; see module docs)
    try:
        web.serve(host=host, port=port, open_browser=open_browser, echo=click.echo)
    except OSError as e:  # port in use, address not available, unknown host name
        raise CliError(f"cannot serve on {host}:{port}: {e.strerror or e}.") from None
