"""The workbench's ASGI application: REST API over :mod:`honed.workflows`, pages, security.

``create_app(config)`` builds a FastAPI app.  The API (``/api/...``, documented by the
OpenAPI schema at ``/openapi.json``) calls workflows only -- the verbs' own
(:mod:`honed.workflows.doe`, ``.probe``, ``.edge``) and the workbench's
(:mod:`honed.workflows.workbench`) -- and the results store (:mod:`honed.store`); the
contract endpoints (``/api/doe/fit``, ``/api/doe/optimize``, ``/api/edge/jobs/{id}``'s
records) return the JSON the command line emits.  Pages and scripts are static files of this
package; Plotly.js is served from the ``plotly`` wheel.

Security (DESIGN.md "serve"): with a token (always off loopback) every request needs it as
``Authorization: Bearer T``, or ``?token=T`` once, which sets an HttpOnly, SameSite=Strict
cookie; tokens are compared in constant time.  On loopback the ``Host`` header must name a
loopback host (DNS rebinding), and a cross-origin ``Origin`` on a state-changing request is
refused.  Every response carries a strict Content Security Policy (no inline script, no
eval).  Uploads stream into per-workspace temporary folders under a size limit; requests
name files by workspace and plain name, never by path.  Every error is a JSON problem
(RFC 9457: ``type``, ``title``, ``status``, ``detail``).
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import importlib.util
import json
import os
import tomllib
import warnings
from collections.abc import Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import Annotated, Any, Literal
from urllib.parse import urlencode, urlsplit

from fastapi import Body, FastAPI, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, RedirectResponse, Response
from pydantic import BaseModel, ConfigDict, Field
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.staticfiles import StaticFiles

import honed
from honed._results import to_jsonable
from honed.errors import DegenerateError, HonedError, HonedWarning, InputError
from honed.web.config import ServeConfig, make_config
from honed.web.jobs import Busy, Jobs
from honed.web.spec import spec_toml
from honed.web.workspaces import NotFound, TooLarge, Workspace, Workspaces, safe_name

__all__ = ["COOKIE", "CSP", "create_app"]

STATIC = Path(__file__).parent / "static"
#: The access cookie (an HMAC of the token, never the token itself).
COOKIE = "honed_session"
CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; "
    "font-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
# Scripts: only this server's files (no inline script, no eval).  Styles: Plotly.js positions
# its SVG and legends with inline style attributes, which no nonce or hash can allow, so
# style-src admits inline styles (they cannot run code).
_SECURITY_HEADERS = {
    "content-security-policy": CSP,
    "x-content-type-options": "nosniff",
    "referrer-policy": "no-referrer",
    "x-frame-options": "DENY",
    "cross-origin-opener-policy": "same-origin",
}
_PAGES = {"/": "index.html", "/doe": "doe.html", "/probe": "probe.html", "/edge": "edge.html"}
_LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1", "[::1]")
_PROBLEM = "application/problem+json"
_captured: ContextVar[list[str] | None] = ContextVar("honed_web_warnings", default=None)

# ------------------------------------------------------------------------------ helpers


def _problem(status: int, detail: str, title: str | None = None) -> JSONResponse:
    titles = {
        400: "Bad request",
        401: "Access token required",
        403: "Forbidden",
        404: "Not found",
        405: "Method not allowed",
        413: "Upload too large",
        422: "Unprocessable input",
        429: "Too many jobs",
        500: "Internal error",
    }
    body = {
        "type": "about:blank",
        "title": title or titles.get(status, "Error"),
        "status": status,
        "detail": " ".join(str(detail).split()) or titles.get(status, "error"),
    }
    return JSONResponse(body, status_code=status, media_type=_PROBLEM)


def _install_warning_hook() -> None:
    """Route HonedWarnings raised in a request's context to that request's list."""
    if getattr(warnings.showwarning, "_honed_web", False):
        return
    original = warnings.showwarning

    def show(
        message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None
    ) -> None:
        sink = _captured.get()
        if sink is not None and issubclass(category, HonedWarning):
            sink.append(" ".join(str(message).split()))
            return
        original(message, category, filename, lineno, file, line)

    show._honed_web = True  # type: ignore[attr-defined]
    warnings.showwarning = show


@contextlib.contextmanager
def _collect() -> Iterator[list[str]]:
    _install_warning_hook()
    warnings.filterwarnings("always", category=HonedWarning)
    sink: list[str] = []
    token = _captured.set(sink)
    try:
        yield sink
    finally:
        _captured.reset(token)


def _json(document: Any, *, warned: list[str] | None = None, status: int = 200) -> JSONResponse:
    headers = {}
    if warned:
        headers["honed-warnings"] = json.dumps(list(dict.fromkeys(warned))[:20])[:4000]
    return JSONResponse(to_jsonable(document), status_code=status, headers=headers)


def _session_value(token: str) -> str:
    return hmac.new(token.encode(), b"honed-serve-session", hashlib.sha256).hexdigest()


def _plotly_js() -> Path | None:
    spec = importlib.util.find_spec("plotly")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / "package_data" / "plotly.min.js"
    return path if path.is_file() else None


# ------------------------------------------------------------------------- request models


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


Name = Annotated[str, Field(min_length=1, max_length=200)]
FileName = Annotated[
    str, Field(min_length=1, max_length=200, description="a file of the workspace")
]
WorkspaceId = Annotated[str, Field(min_length=1, max_length=64)]


class NewWorkspace(_Model):
    """Create a workspace, empty or holding an example's files."""

    example: Literal["doe-paper", "probe-simulated", "edge-synthetic"] | None = None
    scans: int = Field(24, ge=1, le=2000, description="scans of the edge example")


class PreviewRequest(_Model):
    workspace: WorkspaceId
    file: FileName


class FitRequest(_Model):
    """``honed doe fit``: one response of a run table."""

    workspace: WorkspaceId
    file: FileName
    factors: dict[Name, tuple[float, float]] = Field(
        ..., max_length=20, description="name -> [low, high] in natural units (coded -1..+1)"
    )
    response: Name
    model: Annotated[str, Field(max_length=2000)] = "2fi"
    reduce: float | None = Field(None, gt=0, lt=1, description="drop terms above this p")
    hierarchy: bool = False


class StudyRequest(_Model):
    """Fit several responses of a run table for the profiler."""

    workspace: WorkspaceId
    file: FileName
    factors: dict[Name, tuple[float, float]] = Field(..., max_length=20)
    responses: list[Name] = Field(..., min_length=1, max_length=12)
    model: Annotated[str, Field(max_length=2000)] = "quadratic"
    reduce: float | None = Field(None, gt=0, lt=1)
    hierarchy: bool = True
    units: dict[Name, Annotated[str, Field(max_length=40)]] = Field(
        default_factory=dict, max_length=40
    )
    level: float = Field(0.95, ge=0.5, lt=1)


class SpecRequest(_Model):
    """Read an uploaded optimization spec (TOML) for the profiler."""

    workspace: WorkspaceId
    file: FileName
    units: dict[Name, Annotated[str, Field(max_length=40)]] = Field(
        default_factory=dict, max_length=40
    )


class Goal(_Model):
    goal: Literal["maximize", "minimize", "target", "box", "piecewise", "none"] = "none"
    low: float | None = None
    high: float | None = None
    target: float | None = None
    shape: float = 1.0
    shape_high: float = 1.0
    weight: float = 1.0
    points: list[tuple[float, float]] | None = Field(
        None, max_length=50, description="[y, d] pairs of a piecewise goal"
    )


class FactorSetting(_Model):
    name: Name
    low: float
    high: float
    step: float | None = None
    unit: Annotated[str, Field(max_length=40)] = ""


class ResponseSetting(_Model):
    name: Name
    source: Literal["equation", "fit"]
    equation: Annotated[str, Field(max_length=20_000)] | None = None
    data: FileName | None = None
    terms: list[Annotated[str, Field(max_length=200)]] = Field(default_factory=list, max_length=500)
    goal: Goal | None = None
    unit: Annotated[str, Field(max_length=40)] = ""


class Options(_Model):
    """``[options]`` of the spec; a size left out keeps the optimizer's own default."""

    seed: int = Field(0, ge=0, le=2**31)
    n_alternatives: int = Field(5, ge=0, le=20)
    n_screen: int | None = Field(None, ge=16, le=65536)
    n_starts: int | None = Field(None, ge=1, le=64)
    n_candidates: int | None = Field(None, ge=1, le=1024)
    objective: Literal["mean", "pessimistic"] | None = None
    level: float | None = Field(None, gt=0, lt=1)
    strict: bool | None = None


class RegionSetting(_Model):
    """``[region]`` of the spec: a sphere in coded units, linear constraints in natural units."""

    sphere: float | None = Field(None, gt=0, le=100, description="radius in coded units")
    constraints: list[Annotated[str, Field(max_length=500)]] = Field(
        default_factory=list, max_length=20, description='e.g. "v + 100*f <= 40"'
    )
    box: bool = True


class StateRequest(_Model):
    """The DOE page's settings: factors, responses with goals, optimizer options."""

    workspace: WorkspaceId
    factors: list[FactorSetting] = Field(..., min_length=1, max_length=20)
    responses: list[ResponseSetting] = Field(..., min_length=1, max_length=12)
    options: Options = Field(default_factory=lambda: Options.model_validate({}))
    region: RegionSetting | None = None
    title: Annotated[str, Field(max_length=200)] = ""


class Meta(_Model):
    probe: Annotated[str, Field(max_length=100)] = ""
    cmm: Annotated[str, Field(max_length=100)] = ""
    artifact: Annotated[str, Field(max_length=100)] = ""
    operator: Annotated[str, Field(max_length=100)] = ""


class QualifyRequest(_Model):
    """Calibrate a PLT probe, budget its uncertainty and judge it against limits."""

    workspace: WorkspaceId
    measurements: FileName
    artifact: FileName
    limits: FileName | None = None
    method: Literal["linear", "unit"] = "linear"
    loss: Literal["linear", "huber", "soft_l1", "tukey"] = Field(
        "linear", description="least squares or a robust loss (outliers named by data row)"
    )
    artifact_type: Literal["polyhedron", "sphere"] | None = Field(
        None, description="the artifact kind chosen (default: read from the file's header)"
    )
    trials: int = Field(0, ge=0, le=200_000, description="GUM-S1 Monte Carlo trials")
    seed: int = Field(0, ge=0, le=2**31)
    meta: Meta = Field(default_factory=Meta)
    record: bool = Field(False, description="store the calibration (needs meta.probe)")


class EdgeJobRequest(_Model):
    """Measure the hone radius of a workspace's profile files as a batch job."""

    workspace: WorkspaceId
    files: list[FileName] | None = Field(None, max_length=20_000, description="default: all")
    units: Literal["um", "mm"] = "um"
    residual: Literal["vertical", "orthogonal"] = "vertical"
    record: bool = Field(False, description="store the radii (edge SPC)")
    lot: Annotated[str, Field(max_length=100)] = ""
    insert: Annotated[str, Field(max_length=100)] = ""


# --------------------------------------------------------------------------------- the app


def create_app(config: ServeConfig | None = None) -> FastAPI:
    """The workbench application for ``config`` (default: loopback, no token)."""
    cfg = config or make_config()
    spaces = Workspaces(max_upload_bytes=cfg.max_upload_bytes)
    jobs = Jobs(scheduler=cfg.scheduler, store=cfg.store)

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> Any:
        yield
        jobs.close()
        spaces.close()

    app = FastAPI(
        title="honed workbench",
        version=honed.__version__,
        description=(
            "REST API of `honed serve`: upload inputs into a workspace, run the workflows, "
            "fetch results as the JSON the command line emits. Errors are JSON problems "
            "(RFC 9457)."
        ),
        docs_url=None,  # Swagger UI and ReDoc load from a CDN: the schema is at /openapi.json
        redoc_url=None,
        lifespan=lifespan,
    )
    app.state.config = cfg
    app.state.workspaces = spaces
    app.state.jobs = jobs
    session = _session_value(cfg.token) if cfg.token else None

    # -- security --------------------------------------------------------------------

    def _authorized(request: Request) -> bool:
        assert cfg.token is not None and session is not None
        header = request.headers.get("authorization", "")
        if header[:7].lower() == "bearer " and hmac.compare_digest(
            header[7:].strip().encode(), cfg.token.encode()
        ):
            return True
        cookie = request.cookies.get(COOKIE, "")
        return bool(cookie) and hmac.compare_digest(cookie.encode(), session.encode())

    @app.middleware("http")
    async def guard(request: Request, call_next: Any) -> Response:
        host = (request.headers.get("host") or "").rsplit(":", 1)[0].lower()
        if cfg.loopback and cfg.token is None and host not in _LOOPBACK_NAMES:
            response: Response = _problem(
                403,
                f"this server answers to localhost only, not to Host {host[:60]!r}; open "
                f"{cfg.url(with_token=False)}",
            )
            return _secure(response)
        origin = request.headers.get("origin")
        if origin and request.method not in ("GET", "HEAD", "OPTIONS"):
            own = request.headers.get("host", "")
            if urlsplit(origin).netloc.lower() != own.lower():
                return _secure(_problem(403, "cross-origin requests are refused"))
        set_cookie = False
        if cfg.token is not None and not _authorized(request):
            given = request.query_params.get("token")
            if given is not None and hmac.compare_digest(given.encode(), cfg.token.encode()):
                set_cookie = True
                if request.method == "GET" and not request.url.path.startswith("/api/"):
                    rest = [(k, v) for k, v in request.query_params.multi_items() if k != "token"]
                    target = request.url.path + (f"?{urlencode(rest)}" if rest else "")
                    response = RedirectResponse(target, status_code=303)
                    _set_session(response)
                    return _secure(response)
            else:
                if request.url.path.startswith("/api/") or request.url.path == "/openapi.json":
                    response = _problem(
                        401,
                        "this workbench needs its access token: send 'Authorization: Bearer "
                        "TOKEN', or open the address honed serve printed (with ?token=...)",
                    )
                    response.headers["www-authenticate"] = "Bearer"
                else:
                    response = FileResponse(STATIC / "token.html", status_code=401)
                return _secure(response)
        response = await call_next(request)
        if set_cookie:
            _set_session(response)
        return _secure(response)

    def _set_session(response: Response) -> None:
        assert session is not None
        response.set_cookie(
            COOKIE, session, httponly=True, samesite="strict", secure=False, path="/"
        )

    def _secure(response: Response) -> Response:
        for key, value in _SECURITY_HEADERS.items():
            response.headers.setdefault(key, value)
        response.headers.setdefault("cache-control", "no-store")
        return response

    # -- errors ------------------------------------------------------------------------

    @app.exception_handler(NotFound)
    async def _not_found(request: Request, exc: NotFound) -> JSONResponse:
        return _problem(404, str(exc))

    @app.exception_handler(TooLarge)
    async def _too_large(request: Request, exc: TooLarge) -> JSONResponse:
        return _problem(413, str(exc))

    @app.exception_handler(Busy)
    async def _busy(request: Request, exc: Busy) -> JSONResponse:
        return _problem(429, str(exc))

    @app.exception_handler(HonedError)
    async def _honed_error(request: Request, exc: HonedError) -> JSONResponse:
        kind = "Degenerate data" if isinstance(exc, DegenerateError) else None
        return _problem(422, str(exc), kind)

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        parts = []
        for err in exc.errors()[:5]:
            where = ".".join(str(p) for p in err.get("loc", ()) if p != "body")
            parts.append(f"{where or 'request'}: {err.get('msg', 'invalid')}")
        return _problem(422, "; ".join(parts) or "the request does not match the API schema")

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> Response:
        detail = exc.detail if isinstance(exc.detail, str) else "request refused"
        if exc.status_code == 404:
            detail = (
                f"no such address {request.url.path[:100]!r}; the API is listed at /openapi.json"
            )
        return _problem(exc.status_code, detail)

    @app.exception_handler(OSError)
    async def _os_error(request: Request, exc: OSError) -> JSONResponse:
        return _problem(422, f"a file could not be read or written ({exc.strerror or exc})")

    # -- pages and assets --------------------------------------------------------------

    for route, page in _PAGES.items():

        def _page(page: str = page) -> FileResponse:
            return FileResponse(STATIC / page, media_type="text/html")

        app.add_api_route(route, _page, methods=["GET"], include_in_schema=False)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/vendor/plotly.min.js", include_in_schema=False)
    def plotly_js() -> Response:
        path = _plotly_js()
        if path is None:
            return _problem(
                404, "Plotly.js is not installed; install honed with the web extra (plotly)"
            )
        response = FileResponse(path, media_type="text/javascript")
        response.headers["cache-control"] = "max-age=86400"
        return response

    # -- API: general -------------------------------------------------------------------

    @app.get("/api/health", tags=["general"])
    def health() -> dict[str, Any]:
        """Version, store and scheduler in use, upload limit [MiB]."""
        return {
            "status": "ok",
            "version": honed.__version__,
            "scheduler": cfg.scheduler,
            "store": "configured" if cfg.store else "default",
            "max_upload_mb": cfg.max_upload_mb,
            "token_required": cfg.token is not None,
        }

    @app.get("/api/examples", tags=["general"])
    def examples() -> dict[str, str]:
        """The sample inputs a workspace can be created with."""
        from honed.workflows.workbench import EXAMPLES

        return dict(EXAMPLES)

    def _space_doc(space: Workspace) -> dict[str, Any]:
        return {"workspace": space.id, "files": space.files(), "results": space.result_files()}

    @app.post("/api/workspaces", tags=["workspaces"], status_code=201)
    def create_workspace(body: Annotated[NewWorkspace | None, Body()] = None) -> JSONResponse:
        """A new workspace (a temporary folder), empty or with an example's files."""
        space = spaces.create()
        units: dict[str, str] = {}
        if body is not None and body.example is not None:
            from honed.workflows.workbench import example_files

            with _collect():
                made = example_files(body.example, space.inputs, scans=body.scans)
            units = made.units
        return _json({**_space_doc(space), "units": units}, status=201)

    @app.get("/api/workspaces/{workspace}", tags=["workspaces"])
    def get_workspace(workspace: str) -> dict[str, Any]:
        """The files uploaded to a workspace and the results written there."""
        return _space_doc(spaces.get(workspace))

    @app.delete("/api/workspaces/{workspace}", tags=["workspaces"])
    def delete_workspace(workspace: str) -> dict[str, Any]:
        """Remove a workspace and its files."""
        spaces.remove(workspace)
        return {"workspace": workspace, "removed": True}

    @app.put(
        "/api/workspaces/{workspace}/files/{name}",
        tags=["workspaces"],
        status_code=201,
        openapi_extra={
            "requestBody": {
                "required": True,
                "content": {
                    "application/octet-stream": {"schema": {"type": "string", "format": "binary"}}
                },
            }
        },
    )
    async def upload(workspace: str, name: str, request: Request) -> JSONResponse:
        """Upload one file (the raw body); a ``.zip`` is expanded, member by member.

        The name is reduced to a plain file name; the body may be at most the server's
        upload limit (``--max-upload-mb``).
        """
        space = spaces.get(workspace)
        clean = safe_name(name)
        declared = request.headers.get("content-length")
        if declared and declared.isdigit() and int(declared) > spaces.max_upload_bytes:
            raise TooLarge(spaces.limit_message(clean, int(declared)))
        partial = spaces.partial(space)
        size = 0
        try:
            with open(partial, "xb") as handle:
                async for chunk in request.stream():
                    size += len(chunk)
                    if size > spaces.max_upload_bytes:
                        raise TooLarge(spaces.limit_message(clean))
                    handle.write(chunk)
            added = await run_in_threadpool(spaces.accept, space, partial, clean)
        finally:
            if partial.exists():
                partial.unlink()
        return _json({"workspace": space.id, "added": added, "files": space.files()}, status=201)

    @app.get("/api/workspaces/{workspace}/results/{name}", tags=["workspaces"])
    def result_file(workspace: str, name: str) -> FileResponse:
        """Download a result the workbench wrote (QIF, qualification sheet, spec, report)."""
        path = spaces.get(workspace).result(name)
        types = {
            ".qif": "application/xml",
            ".html": "text/html",
            ".toml": "application/toml",
            ".json": "application/json",
            ".jsonl": "application/x-ndjson",
        }
        return FileResponse(
            path,
            media_type=types.get(path.suffix, "application/octet-stream"),
            filename=path.name,
            content_disposition_type="attachment",
        )

    # -- API: DOE -----------------------------------------------------------------------

    @app.post("/api/doe/preview", tags=["doe"])
    def doe_preview(body: PreviewRequest) -> JSONResponse:
        """The columns of a run table, with numeric ranges (the factor picker's defaults)."""
        from honed.workflows.workbench import preview_table

        space = spaces.get(body.workspace)
        with _collect() as warned:
            result = preview_table(space.input(body.file))
        return _json(result.to_dict(), warned=warned)

    @app.post("/api/doe/fit", tags=["doe"])
    def doe_fit(body: FitRequest) -> JSONResponse:
        """``honed doe fit``: the fit's JSON (terms, ANOVA, lack of fit) as the CLI prints it."""
        from honed.workflows import doe

        space = spaces.get(body.workspace)
        with _collect() as warned:
            result = doe.fit(
                space.input(body.file),
                body.factors,
                body.response,
                model=body.model,
                reduce=body.reduce,
                hierarchy=body.hierarchy,
            )
        return _json(result.payload(), warned=warned)

    @app.post("/api/doe/study", tags=["doe"])
    def doe_study(body: StudyRequest) -> JSONResponse:
        """Every chosen response fitted, with diagnostics and the profiler model."""
        from honed.workflows.workbench import doe_study as study

        space = spaces.get(body.workspace)
        with _collect() as warned:
            result = study(
                space.input(body.file),
                body.factors,
                body.responses,
                model=body.model,
                reduce=body.reduce,
                hierarchy=body.hierarchy,
                units=body.units,
                level=body.level,
            )
        doc = result.to_dict()
        doc["warnings"] = list(dict.fromkeys([*doc.get("warnings", []), *warned]))
        return _json(doc, warned=warned)

    def _check_spec_paths(space: Workspace, path: Path) -> None:
        try:
            parsed = tomllib.loads(path.read_text("utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            return  # the spec reader gives the message
        table = parsed.get("responses")
        if not isinstance(table, dict):
            return
        for name, entry in table.items():
            if isinstance(entry, dict) and "data" in entry:
                data = entry["data"]
                if not isinstance(data, str) or safe_name(data) != data:
                    raise InputError(
                        f"[responses.{str(name)[:40]}]: data must name a file uploaded to this "
                        f"workspace (a plain file name, no folders); got {str(data)[:60]!r}"
                    )
                space.input(data)

    @app.post("/api/doe/spec", tags=["doe"])
    def doe_spec(body: SpecRequest) -> JSONResponse:
        """An uploaded optimization spec read for the profiler (its data files uploaded too)."""
        from honed.workflows.workbench import doe_spec_study

        space = spaces.get(body.workspace)
        path = space.input(body.file)
        _check_spec_paths(space, path)
        with _collect() as warned:
            result = doe_spec_study(path, units=body.units)
        doc = result.to_dict()
        doc["warnings"] = list(dict.fromkeys([*doc.get("warnings", []), *warned]))
        return _json(doc, warned=warned)

    def _spec_text(space: Workspace, body: StateRequest) -> str:
        from honed.workflows.workbench import spec_knows_units

        for r in body.responses:
            if r.source == "fit" and r.data is not None:
                space.input(r.data)
        return spec_toml(
            [f.model_dump() for f in body.factors],
            [r.model_dump() for r in body.responses],
            options=body.options.model_dump(),
            region=body.region.model_dump() if body.region is not None else None,
            units_allowed=spec_knows_units(),
            title=body.title or "honed workbench settings",
        )

    def _optimize(space: Workspace, body: StateRequest) -> tuple[Any, str, list[str]]:
        from honed.workflows import doe

        text = _spec_text(space, body)
        hidden = space.inputs / f".spec-{os.urandom(6).hex()}.toml"
        hidden.write_text(text, encoding="utf-8")
        try:
            with _collect() as warned:
                result = doe.optimize(hidden, title=body.title or "workbench settings")
        finally:
            hidden.unlink(missing_ok=True)
        return result, text, warned

    @app.post("/api/doe/optimize", tags=["doe"])
    def doe_optimize(body: StateRequest) -> JSONResponse:
        """``honed doe optimize`` of the page's settings: the optimum JSON as the CLI prints it."""
        result, _, warned = _optimize(spaces.get(body.workspace), body)
        return _json(result.payload(), warned=warned)

    @app.post("/api/doe/spec.toml", tags=["doe"], response_class=Response)
    def doe_spec_download(body: StateRequest) -> Response:
        """The page's settings as an optimization spec (TOML) for ``honed doe optimize``."""
        space = spaces.get(body.workspace)
        text = _spec_text(space, body)
        return Response(
            text,
            media_type="application/toml",
            headers={"content-disposition": 'attachment; filename="workbench-spec.toml"'},
        )

    @app.post("/api/doe/report", tags=["doe"], response_class=Response)
    def doe_report(body: StateRequest) -> Response:
        """The HTML report of the optimum of the page's settings (self-contained)."""
        from honed.workflows import render_report

        result, _, _ = _optimize(spaces.get(body.workspace), body)
        html = render_report(result)
        return Response(
            html,
            media_type="text/html",
            headers={"content-disposition": 'attachment; filename="workbench-report.html"'},
        )

    # -- API: probe ---------------------------------------------------------------------

    @app.post("/api/probe/qualify", tags=["probe"])
    def probe_qualify(body: QualifyRequest) -> JSONResponse:
        """Calibration, GUM budget with U, verdict; QIF and sheet written to the results."""
        from honed.workflows.workbench import qualify_probe

        space = spaces.get(body.workspace)
        meas, art = space.input(body.measurements), space.input(body.artifact)
        limits = space.input(body.limits) if body.limits else None
        with _collect() as warned:
            result = qualify_probe(
                meas,
                artifact=art,
                limits=limits,
                meta=body.meta.model_dump(),
                method=body.method,
                loss=body.loss,
                artifact_type=body.artifact_type,
                trials=body.trials,
                rng=body.seed,
                out=space.results,
            )
        doc = result.to_dict()
        doc["stored"] = None
        if body.record:
            from honed.workflows.store import record_outcome

            if not body.meta.probe:
                raise InputError("give the probe ID (meta.probe) to store the calibration")
            fields = {k: v for k, v in body.meta.model_dump().items() if v}
            stored = record_outcome(result.run, store=cfg.store, inputs=[meas, art], meta=fields)
            doc["stored"] = stored.to_dict()
        for key in ("inputs",):
            qual = doc.get("qualification", {})
            if isinstance(qual, dict) and isinstance(qual.get(key), list):
                for entry in qual[key]:
                    if isinstance(entry, dict) and "path" in entry:
                        entry["path"] = Path(str(entry["path"])).name
        doc["warnings"] = list(dict.fromkeys(warned))
        return _json(doc, warned=warned)

    @app.get("/api/probe/history", tags=["probe"])
    def probe_history(
        probe: Annotated[str, Query(min_length=1, max_length=100)],
    ) -> JSONResponse:
        """The probe's calibrations from the store, with control limits and drift."""
        from honed.store import history

        with _collect() as warned:
            result = history(probe, store=cfg.store)
        return _json(result.to_dict(), warned=warned)

    # -- API: edge ----------------------------------------------------------------------

    @app.post("/api/edge/jobs", tags=["edge"], status_code=202)
    def edge_start(body: EdgeJobRequest) -> JSONResponse:
        """Start a batch job measuring the hone radius of the workspace's files."""
        space = spaces.get(body.workspace)
        names = body.files if body.files is not None else [str(f["name"]) for f in space.files()]
        if not names:
            raise InputError(f"workspace {space.id} has no files; upload profile scans first")
        job = jobs.start(
            space,
            names,
            options={"units": body.units, "residual": body.residual},
            record=body.record,
            fields={"lot": body.lot, "insert": body.insert},
        )
        return _json(job.to_dict(), status=202)

    @app.get("/api/edge/jobs/{job}", tags=["edge"])
    def edge_job(job: str, offset: Annotated[int, Query(ge=0, le=10**7)] = 0) -> JSONResponse:
        """A job's progress, its records from ``offset`` on (the ``edge radius`` JSON) and
        failures."""
        return _json(jobs.get(job).to_dict(offset=offset))

    @app.post("/api/edge/jobs/{job}/cancel", tags=["edge"])
    def edge_cancel(job: str) -> JSONResponse:
        """Cancel a job; what it finished is kept."""
        found = jobs.get(job)
        found.cancel_requested.set()
        return _json(found.to_dict())

    @app.get("/api/edge/jobs/{job}/overlay", tags=["edge"])
    def edge_overlay(
        job: str, file: Annotated[str, Query(min_length=1, max_length=200)]
    ) -> JSONResponse:
        """One profile of a job with its fitted hone circle (for the overlay plot)."""
        from honed.workflows.workbench import profile_overlay

        found = jobs.get(job)
        base = file.split("@", 1)[0]
        if base not in found.files:
            raise NotFound(f"job {found.id} has no file {base[:60]!r}")
        with _collect() as warned:
            result = profile_overlay(
                found.workspace.input(base), units=found.options.get("units", "um"), name=base
            )
        doc = result.to_dict()
        doc["record"]["file"] = base
        doc["record"]["path"] = base
        return _json(doc, warned=warned)

    @app.get("/api/edge/spc", tags=["edge"])
    def edge_spc(
        tolerance: Annotated[str | None, Query(max_length=60, description="LSL:USL [um]")] = None,
        by: Annotated[Literal["lot", "insert", "edge", "site", "scan"] | None, Query()] = None,
        lot: Annotated[str | None, Query(max_length=100)] = None,
    ) -> JSONResponse:
        """Control chart and capability (Cp, Cpk) of the stored edge radii."""
        from honed.store import edge_spc as spc

        filters: dict[str, Any] = {"lot": lot} if lot else {}
        with _collect() as warned:
            result = spc(cfg.store, tolerance=tolerance or None, by=by, **filters)
        return _json(result.to_dict(), warned=warned)

    return app
