"""The explorer's web application (Starlette): the page, its static files and the JSON API.

Routes (every ``/api`` answer is JSON; a user mistake is HTTP 422 ``{"error": "<the API's
one-line message>", "field": "<the field it names>"}``, a path that is no route 404 and a
method a route does not take 405, both of that form, naming ``path`` / ``method``):

========================================  ==================================================
``GET /``                                 the page (``static/index.html``)
``GET /static/{file}``                    its script and style; ``plotly.min.js`` from the
                                          installed ``plotly`` package (no network)
``GET /api``                              this list, as JSON
``GET /api/presets``                      every preset: name, figure, description, range
``GET /api/presets/{name}``               parameters, statement, linear frequencies
``POST /api/system``                      validate a system; parameters and frequencies
                                          (every system input takes a ``mesh_stiffness``:
                                          "rectangular:CR:A[:PHASE]", "fourier:A1[,A2...]",
                                          "none", or {"kind": "rectangular",
                                          "contact_ratio", "amplitude", "phase"} /
                                          {"kind": "fourier", "amplitudes", "phases"})
``POST /api/simulate``                    one steady state: trajectory, class, Poincare
                                          points, spectrum, regime (``?format=nc|csv``: file)
``POST /api/sweep``                       start a sweep / bifurcation job -> ``{"job": id}``
``POST /api/map``                         start a regime-map job
``POST /api/branch``                      start a continuation (HB or shooting) job
``GET /api/jobs/{id}?since=N``            status, progress, ETA, points from N on
``DELETE /api/jobs/{id}``                 cancel (its workers are freed)
``GET /api/jobs/{id}/result.nc|csv``      a finished job's result
========================================  ==================================================

Security: :func:`create_app` with a ``token`` refuses (HTTP 403) every request that does
not carry it (``?token=``, ``Authorization: Bearer``, or the cookie the page gets from its
first ``?token=`` load); :func:`geardyn.web.serve` makes one for any host but loopback.
Bound to loopback, only ``localhost`` / ``127.0.0.1`` / ``[::1]`` Host headers are served
(no DNS rebinding). Bodies above :data:`~geardyn.web.api.CAPS` ``["body_bytes"]`` get 413,
bodies nested deeper than ``["body_depth"]`` levels 400, a job beyond the concurrent cap
429, a body that is not ``application/json`` 415 (so no page of another site can start
work here), and no request names a file-system path.
"""

from __future__ import annotations

import asyncio
import json
import secrets
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager
from http.cookies import SimpleCookie
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from .._validate import GeardynError
from .._version import __version__
from . import api
from .jobs import JobRegistry, TooManyJobs

__all__ = ["create_app", "LOOPBACK", "COOKIE", "plotly_js"]

#: host names that mean this machine only
LOOPBACK = ("127.0.0.1", "localhost", "::1", "[::1]")
#: the cookie that carries the token after a first ``?token=`` load
COOKIE = "geardyn_token"
STATIC = Path(__file__).with_name("static")


def plotly_js() -> Path | None:
    """The ``plotly.min.js`` that the installed ``plotly`` package ships (None without it)."""
    try:
        p = resources.files("plotly") / "package_data" / "plotly.min.js"
    except ModuleNotFoundError:
        return None
    p = Path(str(p))
    return p if p.is_file() else None


class BodyTooLarge(GeardynError):
    pass


class NotJson(GeardynError):
    pass


class Busy(GeardynError):
    """Too many quick requests queued at once (HTTP 429)."""


def _status_of(e: GeardynError) -> int:
    """The HTTP status of a refused request: 413, 415, 429, or 422 (a user mistake)."""
    for cls, status in ((BodyTooLarge, 413), (NotJson, 415), (TooManyJobs, 429), (Busy, 429),
                        (api.BodyTooDeep, 400)):
        if isinstance(e, cls):
            return status
    return 422


def _error(e: Exception, status: int = 422) -> JSONResponse:
    msg = " ".join(str(e).split())
    return JSONResponse({"error": msg, "field": api.field_of(msg)}, status_code=status)


async def _body(request: Request):
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json":
        # (a page of another site cannot send this type here without a CORS preflight,
        # which this server never grants: no cross-site request starts work)
        raise NotJson(f"`content-type` must be application/json (got {ctype or 'none'!r}).")
    cap = api.CAPS["body_bytes"]
    n = request.headers.get("content-length")
    if n is not None and n.isdigit() and int(n) > cap:
        raise BodyTooLarge(f"`body` must be at most {cap:,} bytes (got {int(n):,}).")
    chunks, size = [], 0
    async for c in request.stream():
        size += len(c)
        if size > cap:
            raise BodyTooLarge(f"`body` must be at most {cap:,} bytes (got more).")
        chunks.append(c)
    raw = b"".join(chunks)
    if not raw.strip():
        return {}
    try:
        body = json.loads(raw)
    except RecursionError:  # (the decoder's own stack: nested thousands deep)
        raise api.BodyTooDeep(f"`body` nests deeper than {api.CAPS['body_depth']} levels of "
                              "objects and lists, the explorer's cap.") from None
    except (ValueError, UnicodeDecodeError) as e:
        raise api.ParameterError(f"`body` is not valid JSON ({e}).") from None
    api.check_depth(body)
    return body


def _host_name(header: str) -> str:
    """The host of a Host header, without its port (``[::1]:8765`` -> ``::1``)."""
    h = header.strip().lower()
    if h.startswith("["):
        return h[1:h.find("]")] if "]" in h else h
    return h.split(":")[0]


class _LoopbackHosts:
    """ASGI middleware of a loopback server: serve only Host headers that name this machine,
    so that a page of another site cannot reach it through DNS rebinding (400 otherwise)."""

    ALLOWED = ("127.0.0.1", "localhost", "::1")

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] == "http":
            headers = dict(scope.get("headers") or [])
            host = _host_name(headers.get(b"host", b"").decode("latin-1"))
            if host not in self.ALLOWED:
                resp = JSONResponse({"error": f"`host` {host!r} is not this machine; a "
                                     "loopback explorer answers localhost / 127.0.0.1 / [::1] "
                                     "only", "field": "host"}, status_code=400)  # fmt: skip
                return await resp(scope, receive, send)
        return await self.app(scope, receive, send)


class _TokenGuard:
    """ASGI middleware: refuse (403) requests without the token; set the cookie on a page
    load that brought it in the query."""

    def __init__(self, app, token: str):
        self.app, self.token = app, token

    def _given(self, scope):
        q = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        if "token" in q:
            return q["token"][-1], True
        headers = dict(scope.get("headers") or [])
        auth = headers.get(b"authorization", b"").decode("latin-1")
        if auth.lower().startswith("bearer "):
            return auth[7:].strip(), False
        c = SimpleCookie()
        try:
            c.load(headers.get(b"cookie", b"").decode("latin-1"))
        except Exception:  # noqa: BLE001 -- a malformed cookie header is no token
            return None, False
        return (c[COOKIE].value if COOKIE in c else None), False

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        given, from_query = self._given(scope)
        if given is None or not secrets.compare_digest(given.encode(), self.token.encode()):
            resp = JSONResponse({"error": "`token` missing or wrong: this server needs the "
                                 "token printed when it started (open the URL it printed)",
                                 "field": "token"}, status_code=403)  # fmt: skip
            return await resp(scope, receive, send)
        if not from_query:
            return await self.app(scope, receive, send)

        async def send_cookie(msg):
            if msg["type"] == "http.response.start":
                cookie = f"{COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                msg = {**msg, "headers": list(msg.get("headers", []))
                       + [(b"set-cookie", cookie.encode())]}  # fmt: skip
            await send(msg)

        return await self.app(scope, receive, send_cookie)


def _routes() -> list[str]:
    """The route table of this module's docstring, one line per route (a description that
    wraps onto indented lines is joined to its route)."""
    doc = (__doc__ or "").split("Routes")[1].split("Security")[0]
    rows: list[str] = []
    for ln in doc.splitlines():
        text = " ".join(ln.replace("``", "").split())
        if ln.startswith("``"):
            rows.append(text)
        elif rows and text and ln.startswith(" ") and not set(text) <= {"="}:
            rows[-1] += " " + text
    return rows


def create_app(*, token: str | None = None, host: str = "127.0.0.1", workers: int = 2,
               max_jobs: int = 2, max_pending: int = 8, abandon_s: float = 60.0,
               warmup: bool = True) -> Starlette:
    """The explorer as an ASGI application.

    Parameters
    ----------
    token : str, optional
        Required on every request when given (see module docs).
    host : str
        The address it will be bound to: loopback hosts accept only loopback Host headers.
    workers : int
        Threads for the quick requests (a system's frequencies, one simulated point); a
        job's points run on the study engine's own workers.
    max_jobs : int
        Jobs running at once (one more gets HTTP 429).
    max_pending : int
        Quick requests waiting for or running on those threads (one more gets HTTP 429).
    abandon_s : float
        A running job whose client has not polled it for this long is cancelled.
    warmup : bool
        Load the compiled kernels in the background at start, so that the first click
        does not pay for it.

    Returns
    -------
    starlette.applications.Starlette
        ``app.state.jobs`` is its :class:`~geardyn.web.jobs.JobRegistry`.
    """
    jobs = JobRegistry(max_running=max_jobs, abandon_s=abandon_s)
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="geardyn-web")

    pending = [0]  # quick requests queued or running on the pool

    async def run(fn, *args):
        if pending[0] >= max_pending:
            raise Busy(f"`requests`: {pending[0]} are waiting for a worker, the explorer's "
                       f"cap ({max_pending}); retry when they are answered.")  # fmt: skip
        pending[0] += 1
        try:
            return await asyncio.get_running_loop().run_in_executor(pool, fn, *args)
        finally:
            pending[0] -= 1

    async def guarded(fn, *args, status=200):
        try:
            return JSONResponse(await run(fn, *args), status_code=status)
        except GeardynError as e:
            return _error(e, _status_of(e))

    async def index(request):
        return FileResponse(STATIC / "index.html", media_type="text/html")

    async def plotly(request):
        p = plotly_js()
        if p is None:
            return Response("/* plotly is not installed: pip install 'geardyn[web]' */\n"
                            "document.body.innerHTML = '<p>The explorer needs plotly: pip "
                            "install geardyn[web]</p>';", media_type="text/javascript")
        return FileResponse(p, media_type="text/javascript")

    async def api_index(request):
        return JSONResponse({"geardyn": __version__, "routes": _routes(),
                             "caps": api.CAPS,
                             "physical_fields": api.physical_fields()})  # fmt: skip

    async def presets(request):
        return JSONResponse(api.preset_list())

    async def preset_one(request):
        return await guarded(api.preset_info, request.path_params["name"])

    async def with_body(request, fn, status=200):
        try:
            body = await _body(request)
        except GeardynError as e:
            return _error(e, _status_of(e))
        return await guarded(fn, body, status=status)

    async def system(request):
        return await with_body(request, api.system_info)

    async def simulate(request):
        fmt = request.query_params.get("format")
        if fmt is None:
            return await with_body(request, api.simulate_point)
        try:
            body = await _body(request)
            content, name = await run(api.point_file, body, fmt)
        except GeardynError as e:
            return _error(e, _status_of(e))
        return _file(content, name)

    def starter(fn):
        async def start(request):
            try:
                body = await _body(request)
                job = await run(fn, jobs, body)
            except GeardynError as e:
                return _error(e, _status_of(e))
            return JSONResponse({"job": job.id, "total": job.total}, status_code=202)
        return start

    def _job(request):
        job = jobs.get(request.path_params["id"])
        if job is None:
            return None, JSONResponse({"error": f"`job` {request.path_params['id']!r} is not "
                                       "known (finished jobs are kept for a while only)",
                                       "field": "job"}, status_code=404)  # fmt: skip
        return job, None

    async def job_get(request):
        job, err = _job(request)
        if err:
            return err
        since = request.query_params.get("since", "0")
        if not since.isdigit():
            return _error(api.ParameterError(f"`since` must be an integer >= 0 (got {since!r})."))
        return JSONResponse(api.clean(job.snapshot(int(since))))

    async def job_delete(request):
        job, err = _job(request)
        if err:
            return err
        jobs.cancel(job.id)
        return JSONResponse({"job": job.id, "status": job.status,
                             "cancel_requested": job.cancel.is_set()})  # fmt: skip

    async def job_file(request):
        job, err = _job(request)
        if err:
            return err
        try:
            content, name = await run(api.job_file, job, request.path_params["fmt"])
        except GeardynError as e:
            return _error(e, _status_of(e))
        return _file(content, name)

    routes = [
        Route("/", index),
        Route("/favicon.ico", lambda request: Response(status_code=204)),
        Route("/static/plotly.min.js", plotly),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
        Route("/api", api_index),
        Route("/api/presets", presets),
        Route("/api/presets/{name}", preset_one),
        Route("/api/system", system, methods=["POST"]),
        Route("/api/simulate", simulate, methods=["POST"]),
        Route("/api/sweep", starter(api.start_sweep), methods=["POST"]),
        Route("/api/map", starter(api.start_map), methods=["POST"]),
        Route("/api/branch", starter(api.start_branch), methods=["POST"]),
        Route("/api/jobs/{id}", job_get, methods=["GET"]),
        Route("/api/jobs/{id}", job_delete, methods=["DELETE"]),
        Route("/api/jobs/{id}/result.{fmt}", job_file, methods=["GET"]),
    ]

    @asynccontextmanager
    async def lifespan(app):
        if warmup:
            pool.submit(_warmup)
        try:
            yield
        finally:
            jobs.shutdown()
            pool.shutdown(wait=True, cancel_futures=True)

    async def http_error(request, exc: HTTPException):
        # an /api answer is JSON, its errors too: a path or method that is no route
        if not request.url.path.startswith("/api"):
            return PlainTextResponse(exc.detail, status_code=exc.status_code,
                                     headers=exc.headers)  # fmt: skip
        body: dict[str, str | None]
        if exc.status_code == 404:
            body = {"error": f"`path` {request.url.path!r} is not a route of the explorer's "
                    "API; GET /api lists them", "field": "path"}  # fmt: skip
        elif exc.status_code == 405:
            allowed = (exc.headers or {}).get("allow", "")
            body = {"error": f"`method` {request.method} is not allowed on "
                    f"{request.url.path!r} (allowed: {allowed or 'none'}); GET /api lists "
                    "the routes", "field": "method"}  # fmt: skip
        else:
            body = {"error": " ".join(str(exc.detail).split()), "field": None}
        return JSONResponse(body, status_code=exc.status_code, headers=exc.headers)

    middleware = [Middleware(_LoopbackHosts)] if host in LOOPBACK else []
    if token is not None:
        middleware.append(Middleware(_TokenGuard, token=token))
    handlers: dict = {HTTPException: http_error}  # (Starlette types a handler of Exception)
    app = Starlette(routes=routes, middleware=middleware, lifespan=lifespan,
                    exception_handlers=handlers)  # fmt: skip
    app.state.jobs = jobs
    app.state.token = token
    return app


def _file(content: bytes, name: str) -> Response:
    media = "application/x-netcdf" if name.endswith(".nc") else "text/csv"
    return Response(content, media_type=media,
                    headers={"content-disposition": f'attachment; filename="{name}"'})


def _warmup() -> None:
    """Load the compiled kernels (from Numba's cache) before the first click."""
    try:
        api.simulate_point({"preset": "fig17", "omega": 1.4, "transient": 2, "periods": 4})
    except Exception:  # noqa: BLE001 -- a warm-up failure shows again on the first request
        pass
