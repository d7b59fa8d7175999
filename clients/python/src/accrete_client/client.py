"""A thin client for the accrete HTTP API (``api/openapi.json`` in the repository).

Every method is one or a few HTTP requests; answers are the server's JSON as plain dicts,
except :meth:`Client.outcomes` (a :class:`pandas.DataFrame`) and :meth:`Client.artifact`
(bytes). A request the server refuses raises :class:`AccreteError` with the server's code,
message and offending field; network trouble raises ``httpx`` exceptions.
"""

from __future__ import annotations

import io
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union
from urllib.parse import quote

import httpx
import pandas as pd

from .errors import AccreteError

#: Sweep statuses after which nothing changes any more (``cancelling`` still does).
TERMINAL = frozenset({"succeeded", "failed", "cancelled"})

SweepRef = Union[int, Mapping[str, Any]]


def _sweep_id(ref: SweepRef) -> int:
    """Accept a sweep id or what :meth:`Client.submit` / :meth:`Client.sweep` returned."""
    if isinstance(ref, Mapping):
        ref = ref["id"]
    if isinstance(ref, bool) or not isinstance(ref, int):
        raise TypeError(f"expected a sweep id (int) or a sweep dict, got {ref!r}")
    return ref


def _axes(axes: Union[Mapping[str, Any], Sequence[Mapping[str, Any]]]) -> List[Dict[str, Any]]:
    """``{"v": [10, 20], "b": {"linear": {...}}}`` or the server's list form -> the list form."""
    if isinstance(axes, Mapping):
        out = []
        for name, spec in axes.items():
            if isinstance(spec, Mapping):
                out.append({"name": name, **spec})
            else:
                out.append({"name": name, "values": list(spec)})
        return out
    return [dict(a) for a in axes]


# The outcome CSV's columns of the server, with dtypes that do not depend on the data
# (axis columns are floats; `level` exists for refined sweeps).
_CSV_DTYPES = {
    "run_id": "int64",
    "state": "string",
    "class": "string",
    "sub_label": "string",
    "settled": "boolean",
    "q": "float64",
    "fragment_count": "Int64",
    "largest_remnant_mass_fraction": "float64",
    "largest_remnant_density": "float64",
    "level": "int64",
}


class Client:
    """A connection to one accrete service.

    ``url``: the service, e.g. ``http://127.0.0.1:8080``; ``token``: the bearer token the
    service was started with (needed for submissions, cancels and retries when it has one);
    ``timeout``: seconds per HTTP request.
    """

    def __init__(self, url: str = "http://127.0.0.1:8080", token: Optional[str] = None, timeout: float = 30.0):
        headers = {"Accept": "application/json"}
        if token:
            headers["Authorization"] = f"Bearer {token}"
        self.url = url.rstrip("/")
        self._http = httpx.Client(base_url=self.url, headers=headers, timeout=timeout)

    # -- plumbing ---------------------------------------------------------------------------

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        response = self._http.request(method, path, **kwargs)
        if response.is_success:
            return response
        try:
            body = response.json()
        except ValueError:
            body = None
        if isinstance(body, dict) and "message" in body:
            raise AccreteError(response.status_code, str(body.get("error", "error")), str(body["message"]), body.get("field"))
        text = response.text.strip() or response.reason_phrase
        raise AccreteError(response.status_code, "http_error", f"{method} {path}: {text}")

    def _json(self, method: str, path: str, **kwargs: Any) -> Any:
        return self._request(method, path, **kwargs).json()

    # -- sweeps -----------------------------------------------------------------------------

    def submit(
        self,
        sweep: Optional[Mapping[str, Any]] = None,
        *,
        preset: Optional[str] = None,
        axes: Union[Mapping[str, Any], Sequence[Mapping[str, Any]], None] = None,
        name: Optional[str] = None,
        particles: Optional[int] = None,
        t_end: Optional[float] = None,
        scenario: Optional[Mapping[str, Any]] = None,
        max_attempts: Optional[int] = None,
        profile: Optional[str] = None,
        stop: Optional[Mapping[str, Any]] = None,
        refine: Optional[Mapping[str, Any]] = None,
        idempotency_key: Optional[str] = None,
    ) -> Dict[str, Any]:
        """Submit a sweep; returns ``{"id", "runs", "reused", "replayed"}``.

        Either a whole request body (``sweep``, as in ``api/examples/sweep.json``), or its
        parts: ``preset`` (or a full ``scenario``) with optional ``particles`` and ``t_end``,
        and ``axes`` as ``{"v": [10, 20], "b": {"linear": {"start": 0, "stop": 0.8, "count":
        3}}}`` or the server's list of axis objects; ``profile`` (``"full"``, ``"skips"``,
        ``"screening"``) and ``stop`` (``{"when": "settled"}``) apply to every run, and
        ``refine`` asks for adaptive refinement (``{"axes": ["v", "b"], "budget": 40,
        "max_depth": 3}``). With ``idempotency_key``, submitting the same request again returns
        the same sweep (``replayed``: true, without ``reused``) instead of a new one.
        """
        parts = (preset, axes, name, particles, t_end, scenario, max_attempts, profile, stop, refine)
        if sweep is not None:
            if any(p is not None for p in parts):
                raise ValueError("give either a whole sweep or preset/scenario + axes, not both")
            body = dict(sweep)
        else:
            if (preset is None) == (scenario is None):
                raise ValueError("give exactly one of preset= or scenario= (or a whole sweep)")
            if axes is None:
                raise ValueError("axes= is required")
            base: Dict[str, Any] = {"preset": preset} if preset is not None else {"scenario": dict(scenario or {})}
            if particles is not None:
                base["particles"] = particles
            if t_end is not None:
                base["t_end"] = t_end
            if profile is not None:
                base["profile"] = profile
            if stop is not None:
                base["stop"] = dict(stop)
            axis_list = _axes(axes)
            if name is None:
                names = ", ".join(str(a.get("name")) for a in axis_list)
                name = f"{preset or 'scenario'} over {names}"
            body = {"name": name, "base": base, "axes": axis_list}
            if max_attempts is not None:
                body["max_attempts"] = max_attempts
            if refine is not None:
                body["refine"] = dict(refine)
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key is not None else {}
        return self._json("POST", "/api/v1/sweeps", json=body, headers=headers)

    def sweep(self, sweep_id: SweepRef) -> Dict[str, Any]:
        """A sweep's status, run counts, progress (0 to 1) and ETA in seconds."""
        return self._json("GET", f"/api/v1/sweeps/{_sweep_id(sweep_id)}")

    def sweeps(self, limit: int = 100) -> List[Dict[str, Any]]:
        """The newest sweeps, newest first."""
        return self._json("GET", "/api/v1/sweeps", params={"limit": limit})["sweeps"]

    def wait(
        self,
        sweep_id: SweepRef,
        progress: bool = True,
        poll: float = 1.0,
        timeout: Optional[float] = None,
        max_unreachable: float = 300.0,
    ) -> Dict[str, Any]:
        """Poll until the sweep is succeeded, failed or cancelled; returns the final sweep.

        With ``progress``, a tqdm bar shows the sweep's progress (its share of simulated
        work done), the finished runs and the server's ETA. A sweep that ends ``failed``
        is returned, not raised: look at ``status`` and ``counts``. ``timeout`` (seconds)
        raises :class:`TimeoutError` when the sweep is still going by then. A server that
        does not answer (restarting, a network blip) is polled again; after
        ``max_unreachable`` seconds without an answer the last network error is raised.
        """
        sid = _sweep_id(sweep_id)
        deadline = None if timeout is None else time.monotonic() + timeout
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=100.0, desc=f"sweep {sid}", unit="%", bar_format="{l_bar}{bar}| {n:.0f}% [{elapsed}{postfix}]")
        unreachable_since = None
        try:
            while True:
                try:
                    s = self.sweep(sid)
                    unreachable_since = None
                except httpx.TransportError as e:
                    # The sweep goes on in the service's database; only this view of it is lost.
                    now = time.monotonic()
                    unreachable_since = unreachable_since or now
                    if now - unreachable_since >= max_unreachable:
                        raise
                    if bar is not None:
                        bar.set_postfix_str(f"service unreachable ({type(e).__name__}), retrying")
                    time.sleep(poll)
                    continue
                if bar is not None:
                    c = s.get("counts", {})
                    done = sum(int(c.get(k, 0)) for k in ("succeeded", "failed", "cancelled"))
                    eta = s.get("eta_seconds")
                    eta_text = "?" if eta is None else f"{eta:.0f} s"
                    bar.n = round(100.0 * float(s.get("progress") or 0.0), 1)
                    bar.set_postfix_str(f"{done}/{s.get('runs', 0)} runs, {s.get('status')}, ETA {eta_text}", refresh=False)
                    bar.refresh()
                if s.get("status") in TERMINAL:
                    return s
                if deadline is not None and time.monotonic() >= deadline:
                    raise TimeoutError(f"sweep {sid} is still {s.get('status')} after {timeout} s")
                time.sleep(poll)
        finally:
            if bar is not None:
                bar.close()

    def outcomes(self, sweep_id: SweepRef, x: str, y: Optional[str] = None, **fixed: float) -> pd.DataFrame:
        """The outcome map as a DataFrame: one row per grid point of the slice, with a column
        per sweep axis, then the server's columns: ``run_id``, ``state``, ``class``,
        ``sub_label``, ``settled``, ``q``, ``fragment_count``, ``largest_remnant_mass_fraction``,
        ``largest_remnant_density`` (empty until a run has succeeded). ``x`` and ``y`` name the map's axes; every other axis is fixed at
        ``AXIS=VALUE`` given here, or at its first value.
        """
        params: Dict[str, Any] = {"x": x, "format": "csv", **fixed}
        if y is not None:
            params["y"] = y
        text = self._request("GET", f"/api/v1/sweeps/{_sweep_id(sweep_id)}/outcomes", params=params).text
        # Fixed dtypes, whatever the data: a column of 1s is still a float fraction, and a
        # column with no results yet is still a float column (NaN), not object.
        df = pd.read_csv(io.StringIO(text), dtype=_CSV_DTYPES)
        for column in df.columns:
            if column not in _CSV_DTYPES and pd.api.types.is_numeric_dtype(df[column]):
                df[column] = df[column].astype("float64")
        df.attrs.update({"sweep_id": _sweep_id(sweep_id), "x": x, "y": y})
        return df

    def figure(
        self,
        sweep_id: SweepRef,
        x: Optional[str] = None,
        y: Optional[str] = None,
        format: str = "svg",
        width: Optional[int] = None,
        height: Optional[int] = None,
        path: Optional[str] = None,
        colour: Optional[str] = None,
        marks: Optional[Sequence[Union[float, Sequence[float]]]] = None,
        mark_label: Optional[str] = None,
        **fixed: float,
    ) -> bytes:
        """The outcome map as a paper-ready figure: ``format`` ``"svg"`` or ``"png"``, the same
        axes and fixed values as :meth:`outcomes`, ``width``/``height`` in pixels (at least
        320 × 240; a paper column, 85 mm at 100 dpi, is 340 × 255), ``colour`` ``"class"``
        (default), ``"q"``, ``"density"`` or ``"m1"`` as the dashboard's "colour by".
        ``marks`` rings reference points, each ``(x, y)`` in the map's axis values (a number
        alone on a map over one axis; at most 50, within the axes' values), with one legend
        entry ``mark_label`` (default "marked points", at most 80 characters). Returns the
        bytes; also written to ``path`` when given."""
        if format not in ("svg", "png"):
            raise ValueError('format must be "svg" or "png"')
        params: Dict[str, Any] = dict(fixed)
        for key, value in (
            ("x", x), ("y", y), ("width", width), ("height", height), ("colour", colour), ("mark_label", mark_label),
        ):
            if value is not None:
                params[key] = value
        if marks is not None:
            params["mark"] = [
                str(float(m)) if isinstance(m, (int, float)) else ",".join(str(float(v)) for v in m) for m in marks
            ]
        url = f"/api/v1/sweeps/{_sweep_id(sweep_id)}/outcomes.{format}"
        data = self._request("GET", url, params=params).content
        if path is not None:
            with open(path, "wb") as f:
                f.write(data)
        return data

    def runs(self, sweep_id: SweepRef, state: Optional[str] = None) -> List[Dict[str, Any]]:
        """Every run of the sweep (all pages), optionally only those in ``state``."""
        out: List[Dict[str, Any]] = []
        params: Dict[str, Any] = {"limit": 1000}
        if state is not None:
            params["state"] = state
        while True:
            page = self._json("GET", f"/api/v1/sweeps/{_sweep_id(sweep_id)}/runs", params=params)
            out.extend(page["runs"])
            if page.get("next_after") is None:
                return out
            params["after"] = page["next_after"]

    def cancel(self, sweep_id: SweepRef) -> Dict[str, Any]:
        """Cancel the sweep: pending runs are cancelled, running ones stop at their next step."""
        return self._json("POST", f"/api/v1/sweeps/{_sweep_id(sweep_id)}/cancel")

    def retry_failed(self, sweep_id: SweepRef) -> Dict[str, Any]:
        """Put every failed run of the sweep back in the queue; returns ``{"id", "requeued"}``."""
        return self._json("POST", f"/api/v1/sweeps/{_sweep_id(sweep_id)}/retry-failed")

    # -- runs -------------------------------------------------------------------------------

    def run(self, run_id: int) -> Dict[str, Any]:
        """One run with its full result (outcome and evidence, fragments, diagnostics) or its
        error, and the scenario it ran."""
        return self._json("GET", f"/api/v1/runs/{int(run_id)}")

    def retry(self, run_id: int) -> Dict[str, Any]:
        """Put one failed or cancelled run back in the queue."""
        return self._json("POST", f"/api/v1/runs/{int(run_id)}/retry")

    def artifacts(self, run_id: int) -> List[Dict[str, Any]]:
        """The files a run's result keeps (``result.json``, density images, energy plot, time
        series, final snapshot): ``[{"name", "content_type", "size", "content_encoding",
        "url"}, ...]``; empty until the run has a result."""
        return self._json("GET", f"/api/v1/runs/{int(run_id)}/artifacts")["artifacts"]

    def artifact(self, run_id: int, name: str, path: Optional[str] = None) -> bytes:
        """The bytes of one artifact of a run; also written to ``path`` when given."""
        data = self._request("GET", f"/api/v1/runs/{int(run_id)}/artifacts/{quote(name, safe='')}").content
        if path is not None:
            with open(path, "wb") as f:
                f.write(data)
        return data

    # -- the service ------------------------------------------------------------------------

    def presets(self) -> List[Dict[str, Any]]:
        """The named scenarios a sweep's ``preset`` accepts."""
        return self._json("GET", "/api/v1/presets")["presets"]

    def vocabulary(self) -> Dict[str, Any]:
        """What the service's figures call and colour things: ``axes`` (``name``, ``path``,
        ``label``, ``unit``, ``axis_label``), ``classes`` and ``states`` (``key``, ``label``,
        ``colour``), ``fallback`` colours and ``viridis`` stops."""
        return self._json("GET", "/api/v1/vocabulary")

    def ready(self) -> bool:
        """Whether the service answers and its database does."""
        try:
            self._request("GET", "/readyz")
            return True
        except AccreteError:
            return False
