"""The client against a real ``accrete serve`` (see conftest.py): tiny sweeps of the study's
head-on preset at 300 particles, so each run takes a second or two."""

from __future__ import annotations

import json
import time

import httpx
import pandas as pd
import pytest

from accrete_client import AccreteError, Client

TINY = {"preset": "study-v20-b0", "particles": 300, "t_end": 0.01}


def test_submit_wait_outcomes_and_run(client, capsys, tmp_path):
    sub = client.submit(
        preset="study-v20-b0", particles=300, t_end=0.01,
        axes={"v": [10, 20], "b": [0, 0.5]}, idempotency_key="pytest-map",
    )
    assert sub["runs"] == 4 and sub["replayed"] is False

    final = client.wait(sub["id"], progress=True, poll=0.2, timeout=600)
    assert final["status"] == "succeeded", final
    assert final["counts"]["succeeded"] == 4 and final["progress"] == 1.0
    bar = capsys.readouterr().err
    assert f"sweep {sub['id']}" in bar and "100%" in bar and "4/4 runs" in bar, bar

    df = client.outcomes(sub["id"], x="v", y="b")
    assert isinstance(df, pd.DataFrame)
    assert len(df) == 4
    assert sorted(zip(df["v"], df["b"])) == [(10, 0), (10, 0.5), (20, 0), (20, 0.5)]
    assert {"run_id", "state", "class", "sub_label", "settled", "q", "fragment_count"} <= set(df.columns)
    assert (df["state"] == "succeeded").all()
    assert df["q"].notna().all()
    # dtypes do not depend on the data: every M1/M here is 1, still a float column.
    assert df["largest_remnant_mass_fraction"].dtype == "float64"
    assert df["v"].dtype == "float64" and df["run_id"].dtype == "int64"

    # The map as a figure, SVG or PNG.
    svg = client.figure(sub["id"], x="v", y="b", path=str(tmp_path / "map.svg"))
    assert svg.lstrip().startswith(b"<") and b"<svg" in svg
    png = client.figure(sub["id"], x="v", y="b", format="png", width=640, height=480)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "map.svg").read_bytes() == svg
    # Reference points ringed, with their legend entry; one outside the axes is refused.
    marked = client.figure(sub["id"], x="v", y="b", marks=[(10, 0), (15, 0.25)], mark_label="study runs")
    assert b"study runs" in marked and b"<circle" in marked
    with pytest.raises(AccreteError) as e:
        client.figure(sub["id"], x="v", y="b", marks=[(30, 0)])
    assert (e.value.status, e.value.field) == (422, "mark") and "10 to 20" in e.value.message

    # Each row agrees with the run it names; the run carries its full result.
    for row in df.to_dict("records"):
        run = client.run(row["run_id"])
        assert run["params"] == {"v": row["v"], "b": row["b"]}
        assert run["result"]["class"] == row["class"]
        assert run["result"]["q"] == pytest.approx(row["q"], rel=1e-12)
        assert run["result"]["outcome"] is not None and run["scenario"] is not None

    # The run's files: each listed artifact downloads, PNGs are PNGs, result.json is the result.
    run_id = int(df["run_id"].iloc[0])
    listed = client.artifacts(run_id)
    names = [a["name"] for a in listed]
    assert "result.json" in names and any(n.endswith(".png") for n in names), names
    for a in listed:
        data = client.artifact(run_id, a["name"])
        assert len(data) > 0, a
        if a["name"].endswith(".png"):
            assert data[:8] == b"\x89PNG\r\n\x1a\n", a
    result = json.loads(client.artifact(run_id, "result.json", path=str(tmp_path / "result.json")))
    assert result["q"] == pytest.approx(client.run(run_id)["result"]["q"], rel=1e-12)
    assert json.loads((tmp_path / "result.json").read_text()) == result
    with pytest.raises(AccreteError) as e:
        client.artifact(run_id, "no-such-file.png")
    assert e.value.status == 404

    # Same key, same request: the same sweep, nothing new stored.
    again = client.submit(
        preset="study-v20-b0", particles=300, t_end=0.01,
        axes={"v": [10, 20], "b": [0, 0.5]}, idempotency_key="pytest-map",
    )
    assert (again["id"], again["replayed"]) == (sub["id"], True)
    assert [r["state"] for r in client.runs(sub["id"])] == ["succeeded"] * 4


def test_one_axis_slice_and_fixed_axis(client):
    sub = client.submit({"name": "pytest slice", "base": TINY,
                         "axes": [{"name": "v", "values": [10, 20]}, {"name": "b", "values": [0, 0.5]}]})
    client.wait(sub, progress=False, poll=0.2, timeout=600)
    df = client.outcomes(sub, x="v", b=0.5)
    assert list(df["v"]) == [10, 20] and list(df["b"]) == [0.5, 0.5]


def test_errors_carry_the_servers_field_and_message(client, server):
    with pytest.raises(AccreteError) as e:
        client.submit(preset="study-v20-b0", particles=300, axes={"not_an_axis": [1, 2]})
    assert e.value.status == 422 and e.value.code == "invalid_request"
    assert e.value.field == "axes[0].name"
    assert "not_an_axis" in e.value.message
    assert "[field axes[0].name]" in str(e.value)
    # The README's example, as printed there.
    with pytest.raises(AccreteError) as e:
        client.submit(preset="study-v20-b0", axes={"speed": [10]})
    assert (e.value.status, e.value.field, e.value.message) == (
        422, "axes[0].name", "axes[0].name: speed: no such field `speed` in the scenario")

    with pytest.raises(AccreteError) as e:
        client.submit(preset="no-such-preset", axes={"v": [10]})
    assert (e.value.status, e.value.field) == (422, "base.preset") and "no-such-preset" in e.value.message

    with pytest.raises(AccreteError) as e:
        client.run(999_999)
    assert (e.value.status, e.value.code) == (404, "not_found")

    sub = client.submit({"name": "pytest errors", "base": TINY, "axes": [{"name": "v", "values": [10]}]})
    with pytest.raises(AccreteError) as e:
        client.outcomes(sub, x="nope")
    assert (e.value.status, e.value.field) == (422, "x")

    # Without the token, reads work and writes are refused.
    with Client(server) as anonymous:
        assert anonymous.sweep(sub)["id"] == sub["id"]
        with pytest.raises(AccreteError) as e:
            anonymous.cancel(sub)
        assert (e.value.status, e.value.code) == (401, "unauthorized")

    with pytest.raises(ValueError):
        client.submit({"name": "x"}, preset="study-v20-b0")
    with pytest.raises(ValueError):
        client.submit(preset="study-v20-b0")


def test_cancel_stops_a_sweep(client):
    sub = client.submit(preset="study-v20-b0", particles=300, t_end=0.3, axes={"v": [11, 12, 13, 14, 15, 16]})
    answer = client.cancel(sub)
    assert answer["id"] == sub["id"] and answer["cancelled"] + answer["stopping"] >= 5
    final = client.wait(sub, progress=False, poll=0.2, timeout=600)
    assert final["status"] == "cancelled", final
    assert final["counts"]["cancelled"] >= 5


def test_retry_failed_requeues_failed_runs(client):
    # A time-step floor far above the stable step: the kernel stops with a deterministic
    # `time_step_collapse`, which is not retried on its own.
    sub = client.submit(preset="study-v20-b0", particles=300, t_end=0.01, axes={"numerics.dt_floor": [0.005]})
    final = client.wait(sub, progress=False, poll=0.2, timeout=600)
    assert final["status"] == "failed", final
    (run,) = client.runs(sub, state="failed")
    assert run["error"]["kind"] == "time_step_collapse", run
    assert run["attempt"] == 1

    assert client.retry_failed(sub) == {"id": sub["id"], "requeued": 1}
    final = client.wait(sub, progress=False, poll=0.2, timeout=600)
    assert final["status"] == "failed"
    assert client.run(run["id"])["attempt"] == 2, "the retry ran it once more"
    # One run by hand; a run that succeeded cannot be retried.
    assert client.retry(run["id"]) == {"id": run["id"], "state": "pending"}
    client.wait(sub, progress=False, poll=0.2, timeout=600)
    assert client.run(run["id"])["attempt"] == 3
    done = client.submit({"name": "pytest done", "base": TINY, "axes": [{"name": "v", "values": [10]}]})
    assert client.wait(done, progress=False, poll=0.2, timeout=600)["status"] == "succeeded"
    (ok,) = client.runs(done)
    assert done["id"] in [s["id"] for s in client.sweeps()]
    with pytest.raises(AccreteError) as e:
        client.retry(ok["id"])
    assert (e.value.status, e.value.code) == (409, "conflict") and "succeeded" in e.value.message
    with pytest.raises(AccreteError) as e:
        client.retry_failed(987_654)
    assert e.value.status == 404


def test_wait_times_out(client):
    sub = client.submit(preset="study-v20-b0", particles=300, t_end=0.3, axes={"v": [17, 18, 19]})
    try:
        with pytest.raises(TimeoutError):
            client.wait(sub, progress=False, poll=0.1, timeout=0.3)
    finally:
        client.cancel(sub)


def test_wait_rides_out_a_restart_of_the_service(tmp_path, capsys):
    """A sweep survives the service restarting under `wait` (SIGTERM gives the running
    claim back; the restarted service resumes it on the same database and port)."""
    import socket

    from conftest import TOKEN, start_server, stop_server

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    db = tmp_path / "restart.db"
    proc, url = start_server(db, port)
    with Client(url, token=TOKEN) as c:
        sub = c.submit(preset="study-v20-b0", particles=300, t_end=0.3, axes={"v": [11, 12]})
        import threading

        result = {}
        waiter = threading.Thread(target=lambda: result.update(c.wait(sub, progress=True, poll=0.1, timeout=600)))
        waiter.start()
        stop_server(proc)  # the service goes away mid-sweep...
        with pytest.raises(httpx.TransportError):
            c.sweep(sub)
        time.sleep(1.0)  # several of the waiter's polls (every 0.1 s) find nobody
        proc, _ = start_server(db, port)  # ...and comes back on the same database and port
        try:
            waiter.join(timeout=600)
            assert result.get("status") == "succeeded", result
            assert result["counts"]["succeeded"] == 2
            assert "service unreachable (ConnectError), retrying" in capsys.readouterr().err
        finally:
            stop_server(proc)
    with Client(f"http://127.0.0.1:{port}") as dead:
        with pytest.raises(httpx.TransportError):
            dead.wait(sub, progress=False, poll=0.05, max_unreachable=0.3)


def test_presets_and_readiness(client):
    names = [p["name"] for p in client.presets()]
    assert "study-v20-b0" in names
    assert client.ready()


def test_submit_takes_profile_stop_and_refine(client):
    sub = client.submit(
        preset="study-v20-b0", particles=300, t_end=0.01, axes={"v": [10, 20], "b": [0, 0.5]},
        profile="screening", stop={"when": "settled"}, refine={"axes": ["v", "b"], "budget": 1, "max_depth": 1},
    )
    sweep = client.sweep(sub["id"])
    assert sweep["base"]["numerics"]["courant"] == 0.6, sweep["base"]
    assert sweep["base"]["stop"]["when"] == "settled"
    client.cancel(sub["id"])


def test_palette_is_the_services(server):
    """The colours the client (and the example) use are the ones the service draws."""
    from accrete_client import Client, PALETTE, class_colour
    from accrete_client.palette import FALLBACK

    with Client(server) as c:
        v = c.vocabulary()
    served = {s["key"]: s["colour"] for s in v["classes"] + v["states"]}
    assert served == PALETTE
    assert tuple(v["fallback"]) == FALLBACK
    assert class_colour("at_rest_without_sticking") == served["at_rest_without_sticking"]
    assert class_colour("something_new") in FALLBACK
    assert {a["name"]: a["axis_label"] for a in v["axes"]}["v"] == "impact speed v [m/s]"