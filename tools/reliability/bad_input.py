#!/usr/bin/env python3
"""Bad-input corpus for the headneck HTTP service.

Sends malformed, hostile or out-of-range requests to every operation of
openapi.yaml and checks that each gets a 4xx `application/problem+json`
answer (RFC 9457: string `type`, `title`, `detail`, integer `status` equal
to the HTTP status; `errors`, when present, a list of `{field, message}`)
and never a 5xx, and that the server stays alive (`GET /healthz` after every
10 cases and at the end).

Usage:
    python3 tools/reliability/bad_input.py --base http://127.0.0.1:PORT [--json-out FILE]

Runs against an already running server; standard library only. Side effects
on the server: one small fit job is submitted (population 8, one generation)
and cancelled at once, so that the job endpoints can be probed with a real
id; nothing else the corpus sends is valid enough to be stored.

Exit code 0 only when every case passed, every operation of the served
openapi.yaml was covered and the server stayed alive.
"""

from __future__ import annotations

import argparse
import http.client
import json
import random
import re
import socket
import sys
import threading
import time
import urllib.parse
import uuid

TIMEOUT = 30.0
MAX_BODY = 16 * 1024 * 1024  # the server's default --max-body-bytes
JSON = {"Content-Type": "application/json"}
CSV = {"Content-Type": "text/csv"}
FINISHED = {"succeeded", "failed", "cancelled"}


# --------------------------------------------------------------------------
# HTTP over a raw socket: the body is sent from a thread while the response
# is read, so a server that answers 413 before reading a 20 MB body is
# still heard, and a body may be given as several chunks (the huge arrays
# are built once and never copied into a wrapper).
# --------------------------------------------------------------------------


class Reply:
    def __init__(self, status, headers, body, error=None):
        self.status = status  # int, or None when no response was read
        self.headers = headers  # dict, lower-case names
        self.body = body  # bytes
        self.error = error  # str, transport error

    def ctype(self):
        return self.headers.get("content-type", "")


def body_chunks(body):
    if body is None:
        return []
    if isinstance(body, (bytes, bytearray, memoryview)):
        return [bytes(body)] if len(body) else []
    return [c for c in body if len(c)]


def request(base, method, path, headers=None, body=None, timeout=TIMEOUT):
    """One request on a fresh connection (`Connection: close`)."""
    u = urllib.parse.urlsplit(base)
    host, port = u.hostname, u.port or 80
    chunks = body_chunks(body)
    length = sum(len(c) for c in chunks)
    hdrs = {"Host": f"{host}:{port}", "Connection": "close", "User-Agent": "headneck-bad-input/1"}
    hdrs.update(headers or {})
    if body is not None and not any(k.lower() == "content-length" for k in hdrs):
        hdrs["Content-Length"] = str(length)
    head = f"{method} {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in hdrs.items()) + "\r\n"
    return exchange(host, port, [head.encode("latin-1")] + chunks, method, timeout)


def exchange(host, port, chunks, method="GET", timeout=TIMEOUT):
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as e:
        return Reply(None, {}, b"", f"connect: {e}")
    sock.settimeout(timeout)
    send_err = []

    def sender():
        try:
            for c in chunks:
                sock.sendall(c)
        except OSError as e:  # the server may stop reading after answering
            send_err.append(e)

    th = threading.Thread(target=sender, daemon=True)
    th.start()
    try:
        resp = http.client.HTTPResponse(sock, method=method)
        resp.begin()
        data = resp.read()
        hdrs = {k.lower(): v for k, v in resp.getheaders()}
        return Reply(resp.status, hdrs, data)
    except (OSError, http.client.HTTPException) as e:
        extra = f"; send: {send_err[0]}" if send_err else ""
        return Reply(None, {}, b"", f"{type(e).__name__}: {e}{extra}")
    finally:
        th.join(timeout)
        try:
            sock.close()
        except OSError:
            pass


# --------------------------------------------------------------------------
# Checks
# --------------------------------------------------------------------------


def problem_issues(r: Reply):
    """What is wrong with `r` as a problem+json answer (empty if fine)."""
    out = []
    ct = r.ctype().split(";")[0].strip().lower()
    if ct != "application/problem+json":
        out.append(f"content-type {r.ctype()!r}, not application/problem+json")
    try:
        doc = json.loads(r.body.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        out.append("body is not JSON")
        return out
    if not isinstance(doc, dict):
        return out + ["body is not a JSON object"]
    for k in ("type", "title", "detail"):
        if not isinstance(doc.get(k), str):
            out.append(f"`{k}` missing or not a string")
    st = doc.get("status")
    if not isinstance(st, int) or isinstance(st, bool):
        out.append("`status` missing or not an integer")
    elif st != r.status:
        out.append(f"`status` {st} differs from HTTP {r.status}")
    if "errors" in doc:
        errs = doc["errors"]
        if not isinstance(errs, list):
            out.append("`errors` is not a list")
        else:
            for e in errs:
                if not (isinstance(e, dict) and isinstance(e.get("field"), str)
                        and isinstance(e.get("message"), str)):
                    out.append(f"bad `errors` item {e!r}"[:120])
                    break
                f = e["field"]
                if not (f == "" or f.startswith("/") or f.startswith("?")):
                    out.append(f"`errors` field {f!r} is not a JSON pointer or ?param")
                    break
    return out


def judge(case, r: Reply):
    """(ok, reason) for one case."""
    exp = case["expect"]
    if case.get("raw"):
        # Any response or a closed connection, as long as it is not a 5xx.
        if r.status is not None and r.status >= 500:
            return False, f"5xx to a garbage request: {r.status}"
        return True, ""
    if r.status is None:
        return False, f"no response ({r.error})"
    if r.status >= 500:
        return False, f"server error {r.status}"
    if exp == "any":  # legitimately accepted input: anything but a 5xx
        if 400 <= r.status < 500:
            iss = problem_issues(r)
            if iss:
                return False, "; ".join(iss)
        return True, ""
    if not 400 <= r.status < 500:
        return False, f"expected {fmt_expect(exp)}, got {r.status}"
    if exp != "4xx" and r.status not in exp:
        return False, f"expected {fmt_expect(exp)}, got {r.status}"
    iss = problem_issues(r)
    if iss:
        return False, "; ".join(iss)
    return True, ""


def fmt_expect(exp):
    if isinstance(exp, str):
        return exp
    return "/".join(str(x) for x in sorted(exp))


# --------------------------------------------------------------------------
# Corpus
# --------------------------------------------------------------------------


def j(obj) -> bytes:
    return json.dumps(obj, separators=(",", ":")).encode()


def with_value(template: str, value: str) -> bytes:
    """`template` with `@` replaced by the raw JSON text `value`."""
    return template.replace("@", value).encode()


ADM_T = '{"cases":[{"configuration":{"c7_deg":@,"oc_deg":0},"point":{"landmark":"com"}}]}'
ADM_OK = {"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}}]}
SWEEP_OK = {"c7_deg": {"from": 0, "to": 10, "steps": 2}, "oc_deg": {"from": 0, "to": 0, "steps": 1},
            "contact": {"point": {"landmark": "chin"}}}
PROF_OK = {"configuration": {"c7_deg": 0, "oc_deg": 0}, "samples": 5}
SIM_OK = {"joints": {"subject": 2, "activation": 1},
          "force": {"type": "half_sine", "peak": 180, "duration": 0.07},
          "duration": 0.3, "sample_rate": 1000}
ACT_OK = {"impulse": 6, "durations": [0.01], "levels": [0, 1], "subjects": [1]}
KIN_CSV_OK = (b"t,angular_velocity,angular_acceleration,linear_acceleration\n"
              b"0,0,0,0\n0.005,5,2000,300\n0.01,10,1500,600\n0.015,12,0,300\n0.02,12,-500,0\n")
TRIAL_CSV_OK = b"t,force_x,force_y,angular_velocity\n" + b"".join(
    f"{i * 0.001:.3f},{-100.0 if 5 <= i <= 30 else 0.0},0,{0.01 * i}\n".encode() for i in range(51))


def deep(obj_field):
    """A copy of dict `obj_field` (one level is enough for these tweaks)."""
    return json.loads(json.dumps(obj_field))


def variant(base, **over):
    """The body `base` with top-level fields replaced, encoded."""
    b = deep(base)
    b.update(over)
    return j(b)


def fit_json_ok():
    t = [round(i * 0.001, 6) for i in range(51)]
    w = [0.01 * i for i in range(51)]
    return {"trials": [{"force": {"type": "half_sine", "peak": 180, "duration": 0.02},
                        "measured": {"t": t, "angular_velocity": w}}],
            "options": {"population": 8, "generations": 1}, "seed": 7}


def multipart(parts, boundary="hnBOUNDARY7f3a", close=True):
    """multipart/form-data body; parts = [(name, filename, ctype, data)]."""
    out = []
    for name, filename, ctype, data in parts:
        disp = f'Content-Disposition: form-data; name="{name}"'
        if filename:
            disp += f'; filename="{filename}"'
        h = disp + "\r\n" + (f"Content-Type: {ctype}\r\n" if ctype else "") + "\r\n"
        out.append(f"--{boundary}\r\n".encode() + h.encode() + data + b"\r\n")
    if close:
        out.append(f"--{boundary}--\r\n".encode())
    return b"".join(out)


MP = {"Content-Type": "multipart/form-data; boundary=hnBOUNDARY7f3a"}


def build_corpus(job_id):
    """The cases. `job_id` is a real (cancelled) job, or None."""
    rnd = random.Random(20240611)
    garbage = rnd.randbytes(4096)
    nuls = b"\x00" * 2048
    bad_utf8 = b'{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"\xff\xfe\xc0\xaf"}}]}'
    # Deep nesting is well-formed JSON: serde_json stops at 128 levels (400)
    # unless a typed error comes first (422); both are fine, a 5xx is not.
    nested_arrays = b"[" * 10000 + b"]" * 10000
    nested_objects = b'{"a":' * 10000 + b"1" + b"}" * 10000
    # Huge arrays, built once: 8 M zeros (16 000 001 bytes, under the 16 MiB
    # limit once wrapped) and 10 M zeros (20 000 001 bytes, over it).
    zeros_8m = b"[" + b"0," * (8_000_000 - 1) + b"0]"
    zeros_10m = b"[" + b"0," * (10_000_000 - 1) + b"0]"
    assert len(zeros_8m) + 64 < MAX_BODY < len(zeros_10m)
    big = str(2 ** 70)
    rand_id = str(uuid.uuid4())
    real = job_id or rand_id

    C = []

    def add(op, name, method, path, headers=None, body=None, expect="4xx", **kw):
        C.append(dict(op=op, name=name, method=method, path=path, headers=headers or {},
                      body=body, expect=expect, **kw))

    # ---- POST /v1/admittance ------------------------------------------------
    op, p = "POST /v1/admittance", "/v1/admittance"
    add(op, "random bytes", "POST", p, JSON, garbage, {400})
    add(op, "NUL bytes", "POST", p, JSON, nuls, {400})
    add(op, "invalid UTF-8 in a string", "POST", p, JSON, bad_utf8, {400})
    # A body that is an array is refused as one (422 at `""`), its syntax
    # read without recursion; 400 had been serde's recursion limit.
    add(op, "10000 nested arrays", "POST", p, JSON, nested_arrays, {400, 422})
    add(op, "10000 nested objects in model", "POST", p, JSON,
        b'{"model":' + nested_objects + b',"cases":[]}', {400, 422})
    add(op, "c7_deg 1e400", "POST", p, JSON, with_value(ADM_T, "1e400"), {422})
    add(op, "c7_deg -1e400", "POST", p, JSON, with_value(ADM_T, "-1e400"), {422})
    add(op, "c7_deg 1e308 (out of [-180,180])", "POST", p, JSON, with_value(ADM_T, "1e308"), {422})
    add(op, "lower_link_length 1e308", "POST", p, JSON,
        j({**ADM_OK, "model": {"lower_link_length": 1e308}}), {422})
    add(op, "point x 1e308 (answered nulls in a 200 before the ±10 m bound)", "POST", p, JSON,
        b'{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"x":1e308,"y":0}}]}', {422})
    add(op, "point in millimetres", "POST", p, JSON,
        b'{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"x":93,"y":-116}}]}', {422})
    add(op, "c7_deg \"NaN\" string", "POST", p, JSON, with_value(ADM_T, '"NaN"'), {422})
    add(op, "c7_deg \"Infinity\" string", "POST", p, JSON, with_value(ADM_T, '"Infinity"'), {422})
    add(op, "c7_deg bare NaN token", "POST", p, JSON, with_value(ADM_T, "NaN"), {400})
    add(op, "c7_deg bare Infinity token", "POST", p, JSON, with_value(ADM_T, "Infinity"), {400})
    add(op, "c7_deg bare -Infinity token", "POST", p, JSON, with_value(ADM_T, "-Infinity"), {400})
    add(op, "cases is an object", "POST", p, JSON, b'{"cases":{"configuration":{}}}', {422})
    add(op, "cases is null", "POST", p, JSON, b'{"cases":null}', {422})
    add(op, "configuration null", "POST", p, JSON,
        b'{"cases":[{"configuration":null,"point":{"landmark":"com"}}]}', {422})
    add(op, "top level is an array", "POST", p, JSON, b"[1,2,3]", {422})
    add(op, "empty body", "POST", p, JSON, b"", {400})
    add(op, "truncated JSON", "POST", p, JSON, j(ADM_OK)[:37], {400})
    add(op, "Content-Type text/plain", "POST", p, {"Content-Type": "text/plain"}, j(ADM_OK), {415})
    add(op, "Content-Type application/xml", "POST", p, {"Content-Type": "application/xml"},
        b"<cases><case/></cases>", {415})
    add(op, "no Content-Type", "POST", p, {}, j(ADM_OK), {415})
    add(op, "unknown top-level field", "POST", p, JSON, j({**ADM_OK, "colour": "red"}), {422})
    add(op, "unknown field in a case", "POST", p, JSON,
        b'{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"com"},"extra":1}]}', {422})
    add(op, "duplicate field", "POST", p, JSON,
        b'{"cases":[],"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"com"}}]}', {422})
    add(op, "zero direction", "POST", p, JSON,
        b'{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"com"},"direction":[0,0]}]}', {422})
    add(op, "point with two forms", "POST", p, JSON,
        b'{"cases":[{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"com","x":0,"y":0}}]}', {422})
    add(op, "cases: 8M zeros (16 MB, under limit)", "POST", p, JSON,
        [b'{"cases":', zeros_8m, b"}"], {422})
    add(op, "10M zeros (20 MB, over limit)", "POST", p, JSON, [b'{"cases":', zeros_10m, b"}"], {413})
    add(op, "wrong method GET", "GET", p, expect={405})

    # ---- POST /v1/sweeps ----------------------------------------------------
    op, p = "POST /v1/sweeps", "/v1/sweeps"

    def sweep(**over):
        return variant(SWEEP_OK, **over)

    add(op, "random bytes", "POST", p, JSON, garbage, {400})
    # Over the synchronous limit (default 2e6 cells) a grid runs as a job,
    # answered as JSON: another ?format is refused, not answered with JSON.
    wide = {"from": -40, "to": 40, "steps": 1500}
    add(op, "job-sized grid as ?format=png", "POST", p + "?format=png", JSON,
        sweep(c7_deg=wide, oc_deg=wide), {422})
    add(op, "axis of 1000001 steps", "POST", p, JSON,
        sweep(c7_deg={"from": 0, "to": 0, "steps": 1}, oc_deg={"from": -90, "to": 90, "steps": 1000001}), {422})
    add(op, "10000 nested arrays in contact", "POST", p, JSON,
        b'{"c7_deg":{"from":0,"to":1,"steps":1},"oc_deg":{"from":0,"to":1,"steps":1},"contact":'
        + nested_arrays + b"}", {400, 422})
    add(op, "steps 2**70", "POST", p, JSON,
        with_value('{"c7_deg":{"from":0,"to":10,"steps":@},"oc_deg":{"from":0,"to":0,"steps":1},'
                   '"contact":{"point":{"landmark":"chin"}}}', big), {422})
    add(op, "steps 1e308", "POST", p, JSON,
        with_value('{"c7_deg":{"from":0,"to":10,"steps":@},"oc_deg":{"from":0,"to":0,"steps":1},'
                   '"contact":{"point":{"landmark":"chin"}}}', "1e308"), {422})
    add(op, "steps -1", "POST", p, JSON, sweep(c7_deg={"from": 0, "to": 1, "steps": -1}), {422})
    add(op, "2**32 x 2**32 cells (u64 overflow)", "POST", p, JSON,
        sweep(c7_deg={"from": 0, "to": 1, "steps": 2 ** 32}, oc_deg={"from": 0, "to": 1, "steps": 2 ** 32}),
        {422})
    add(op, "steps 2**62 x 4", "POST", p, JSON,
        sweep(c7_deg={"from": 0, "to": 1, "steps": 2 ** 62}, oc_deg={"from": 0, "to": 1, "steps": 4}), {422})
    add(op, "from \"-Infinity\" string", "POST", p, JSON,
        sweep(c7_deg={"from": "-Infinity", "to": 1, "steps": 2}), {422})
    add(op, "from bare NaN token", "POST", p, JSON,
        b'{"c7_deg":{"from":NaN,"to":1,"steps":2},"oc_deg":{"from":0,"to":0,"steps":1},'
        b'"contact":{"point":{"landmark":"chin"}}}', {400})
    add(op, "contact {}", "POST", p, JSON, sweep(contact={}), {422})
    add(op, "contact point and plane", "POST", p, JSON,
        sweep(contact={"point": {"landmark": "chin"}, "plane": {"normal": [-1, 0]}}), {422})
    # serde accepts a struct as a positional array ([from, to, steps]); the
    # schema says object, but this is lenient, not harmful: anything but 5xx.
    add(op, "c7_deg as positional [from,to,steps]", "POST", p, JSON, sweep(c7_deg=[0, 10, 2]), "any")
    add(op, "c7_deg as 2-element array", "POST", p, JSON, sweep(c7_deg=[0, 10]), {422})
    add(op, "unknown field in range", "POST", p, JSON,
        sweep(c7_deg={"from": 0, "to": 1, "steps": 2, "step": 0.5}), {422})
    add(op, "plane normal: 8M zeros", "POST", p, JSON,
        [b'{"c7_deg":{"from":0,"to":1,"steps":1},"oc_deg":{"from":0,"to":1,"steps":1},'
         b'"contact":{"plane":{"normal":', zeros_8m, b"}}}"], {422})
    # An axis repeating one angle answered a 500 as a heatmap.
    add(op, "from = to with steps 3, as PNG", "POST", p + "?format=png", JSON,
        sweep(oc_deg={"from": 5, "to": 5, "steps": 3}), {422})
    add(op, "?format=bogus", "POST", p + "?format=bogus", JSON, j(SWEEP_OK), {422})
    add(op, "?format=npy&field=bogus", "POST", p + "?format=npy&field=bogus", JSON, j(SWEEP_OK), {422})
    add(op, "unknown query parameter", "POST", p + "?colour=red", JSON, j(SWEEP_OK), {422})
    add(op, "Accept: image/gif only", "POST", p, {**JSON, "Accept": "image/gif"}, j(SWEEP_OK), {406})
    add(op, "Content-Type text/plain", "POST", p, {"Content-Type": "text/plain"}, j(SWEEP_OK), {415})
    add(op, "10M zeros (20 MB, over limit)", "POST", p, JSON, [b'{"c7_deg":', zeros_10m, b"}"], {413})

    # ---- POST /v1/profile-admittance ---------------------------------------
    op, p = "POST /v1/profile-admittance", "/v1/profile-admittance"

    def prof(**over):
        return variant(PROF_OK, **over)

    add(op, "NUL bytes", "POST", p, JSON, nuls, {400})
    add(op, "invalid UTF-8", "POST", p, JSON, b'{"configuration":{"c7_deg":0,"oc_deg":0},"profile":"\xc3\x28"}', {400})
    add(op, "?format=bogus", "POST", p + "?format=bogus", JSON, j(PROF_OK), {422})
    add(op, "?format=png (not offered)", "POST", p + "?format=png", JSON, j(PROF_OK), {406, 422})
    add(op, "profile with one vertex", "POST", p, JSON, prof(profile=[[0, 0]]), {422})
    add(op, "profile all coincident", "POST", p, JSON, prof(profile=[[0.1, 0.1]] * 5), {422})
    add(op, "profile unknown name", "POST", p, JSON, prof(profile="no_such_profile"), {422})
    add(op, "profile vertex 1e308", "POST", p, JSON, prof(profile=[[0, 0], [1e308, 0]]), {422})
    add(op, "profile vertex with 3 coordinates", "POST", p, JSON, prof(profile=[[0, 0, 0], [1, 1, 1]]), {422})
    add(op, "profile 10001 vertices", "POST", p, JSON,
        prof(samples=None, profile=[[0.001 * i, 0.0] for i in range(10001)]), {422})
    add(op, "samples 2**70", "POST", p, JSON, with_value('{"configuration":{"c7_deg":0,"oc_deg":0},"samples":@}', big), {422})
    add(op, "samples 0", "POST", p, JSON, prof(samples=0), {422})
    add(op, "oc_deg -1e400", "POST", p, JSON, b'{"configuration":{"c7_deg":0,"oc_deg":-1e400}}', {422})
    add(op, "configuration is a string", "POST", p, JSON, prof(configuration="upright"), {422})
    add(op, "empty body", "POST", p, JSON, b"", {400})
    add(op, "10M zeros (20 MB, over limit)", "POST", p, JSON, [b'{"profile":', zeros_10m, b"}"], {413})

    # ---- POST /v1/simulations ----------------------------------------------
    op, p = "POST /v1/simulations", "/v1/simulations"

    def sim(**over):
        return variant(SIM_OK, **over)

    add(op, "sample_rate 2**70", "POST", p, JSON, sim(sample_rate=2 ** 70), {422})
    add(op, "duration 1e308", "POST", p, JSON, sim(duration=1e308), {422})
    add(op, "duration -1", "POST", p, JSON, sim(duration=-1), {422})
    add(op, "peak 1e300 N (overflowed the integration before the 1e9 N bound)", "POST", p, JSON,
        sim(force={"type": "half_sine", "peak": 1e300, "duration": 0.07}), {422})
    add(op, "k_c7 1e300 (overflowed the integration before the 1e9 bound)", "POST", p, JSON,
        sim(joints={"k_c7": 1e300, "k_oc": 1, "b_c7": 1, "b_oc": 1}), {422})
    add(op, "pulse start 5 (ms sent as s: after the window)", "POST", p, JSON,
        sim(force={"type": "half_sine", "peak": 180, "duration": 0.07, "start": 5}), {422})
    add(op, "duration \"0.3\" string", "POST", p, JSON, sim(duration="0.3"), {422})
    add(op, "duration bare Infinity", "POST", p, JSON,
        b'{"joints":{"subject":2},"force":{"type":"impulse","impulse":1,"duration":0.01},"duration":Infinity}', {400})
    add(op, "force type bogus", "POST", p, JSON, sim(force={"type": "bogus", "peak": 1, "duration": 0.01}), {422})
    add(op, "force null", "POST", p, JSON, sim(force=None), {422})
    add(op, "joints missing", "POST", p, JSON, j({k: v for k, v in SIM_OK.items() if k != "joints"}), {422})
    add(op, "joints subject 2**70", "POST", p, JSON, sim(joints={"subject": 2 ** 70}), {422})
    add(op, "trace t not increasing", "POST", p, JSON,
        sim(force={"type": "trace", "t": [0, 0.01, 0.005], "fx": [0, 1, 0], "fy": [0, 0, 0]}), {422})
    add(op, "trace fx length mismatch", "POST", p, JSON,
        sim(force={"type": "trace", "t": [0, 0.01, 0.02], "fx": [0, 1], "fy": [0, 0, 0]}), {422})
    add(op, "trace t: 8M zeros", "POST", p, JSON,
        [b'{"joints":{"subject":2},"duration":0.1,"force":{"type":"trace","t":', zeros_8m, b"}}"], {422})
    add(op, "tolerances rtol 0", "POST", p, JSON, sim(tolerances={"rtol": 0}), {422})
    add(op, "?format=bogus", "POST", p + "?format=bogus", JSON, j(SIM_OK), {422})
    add(op, "Accept: application/xml only", "POST", p, {**JSON, "Accept": "application/xml"}, j(SIM_OK), {406})
    add(op, "truncated JSON", "POST", p, JSON, j(SIM_OK)[:-3], {400})
    add(op, "Content-Type application/xml", "POST", p, {"Content-Type": "application/xml"},
        b'<?xml version="1.0"?><simulation/>', {415})
    add(op, "10000 nested objects in force", "POST", p, JSON,
        b'{"joints":{"subject":1},"duration":0.1,"force":' + nested_objects + b"}", {400, 422})
    add(op, "10M zeros (20 MB, over limit)", "POST", p, JSON, [b'{"force":{"type":"trace","t":', zeros_10m, b"}}"], {413})

    # ---- POST /v1/studies/activation ---------------------------------------
    op, p = "POST /v1/studies/activation", "/v1/studies/activation"

    def act(**over):
        return variant(ACT_OK, **over)

    add(op, "random bytes", "POST", p, JSON, garbage[::-1], {400})
    add(op, "durations []", "POST", p, JSON, act(durations=[]), {422})
    add(op, "durations 101 entries", "POST", p, JSON, act(durations=[0.01] * 101), {422})
    add(op, "duration 2 s (> 1)", "POST", p, JSON, act(durations=[2.0]), {422})
    add(op, "impulse 0", "POST", p, JSON, act(impulse=0), {422})
    add(op, "impulse 1e400", "POST", p, JSON, b'{"impulse":1e400,"durations":[0.01]}', {422})
    add(op, "impulse \"NaN\" string", "POST", p, JSON, act(impulse="NaN"), {422})
    add(op, "levels [2]", "POST", p, JSON, act(levels=[2]), {422})
    add(op, "levels 22 entries", "POST", p, JSON, act(levels=[0.0] * 22), {422})
    add(op, "subjects [99]", "POST", p, JSON, act(subjects=[99]), {422})
    add(op, "subjects [\"x\"]", "POST", p, JSON, act(subjects=["x"]), {422})
    add(op, "subjects is an object", "POST", p, JSON, act(subjects={"1": 1}), {422})
    add(op, "subjects [1, 1] (a repeat)", "POST", p, JSON, act(subjects=[1, 1]), {422})
    add(op, "subject pair with a third key", "POST", p, JSON,
        act(subjects=[{"relaxed": {"subject": 1}, "tensed": {"subject": 1, "activation": 1},
                       "medium": {"subject": 1}}]), {422})
    add(op, "subject pair side of the wrong type", "POST", p, JSON,
        act(subjects=[{"relaxed": {"subject": "one"}, "tensed": {"subject": 1}}]), {422})
    add(op, "subject pair without tensed", "POST", p, JSON,
        act(subjects=[{"relaxed": {"subject": 1}}]), {422})
    add(op, "durations: 8M zeros", "POST", p, JSON, [b'{"impulse":6,"durations":', zeros_8m, b"}"], {422})
    add(op, "unknown field", "POST", p, JSON, act(duration=0.01), {422})
    add(op, "Content-Type text/plain", "POST", p, {"Content-Type": "text/plain"}, j(ACT_OK), {415})
    add(op, "10M zeros (20 MB, over limit)", "POST", p, JSON, [b'{"impulse":6,"durations":', zeros_10m, b"}"], {413})

    # ---- POST /v1/kinematics/metrics ---------------------------------------
    op, p = "POST /v1/kinematics/metrics", "/v1/kinematics/metrics"
    add(op, "CSV missing header row", "POST", p, CSV, b"0,0,0,0\n0.005,5,2000,300\n", {422})
    add(op, "CSV ragged rows", "POST", p, CSV,
        b"t,angular_velocity\n0,0\n0.005,5,7\n0.01\n", {400, 422})
    add(op, "CSV non-numeric cell", "POST", p, CSV, b"t,angular_velocity\n0,0\n0.005,fast\n", {422})
    add(op, "CSV time not increasing", "POST", p, CSV,
        b"t,angular_velocity\n0,0\n0.01,5\n0.005,6\n0.02,1\n", {422})
    add(op, "CSV repeated time", "POST", p, CSV, b"t,angular_velocity\n0,0\n0,5\n", {422})
    add(op, "CSV NaN cell", "POST", p, CSV, b"t,angular_velocity\n0,0\n0.005,NaN\n", {422})
    add(op, "CSV inf time", "POST", p, CSV, b"t,angular_velocity\n0,0\ninf,1\n", {422})
    add(op, "CSV header only", "POST", p, CSV, b"t,angular_velocity\n", {422})
    add(op, "CSV empty body", "POST", p, CSV, b"", {400, 422})
    add(op, "CSV unknown column", "POST", p, CSV, b"t,speed\n0,0\n0.01,1\n", {422})
    add(op, "CSV linear_acceleration_x without _y", "POST", p, CSV,
        b"t,linear_acceleration_x\n0,0\n0.01,1\n", {422})
    add(op, "CSV invalid UTF-8", "POST", p, CSV, b"t,angular_velocity\n0,\xff\xfe\n0.01,1\n", {400, 422})
    add(op, "CSV binary garbage", "POST", p, CSV, garbage, {400, 422})
    add(op, "CSV 1 000 001 rows (over --max-samples)", "POST", p, CSV,
        [b"t,angular_velocity\n", b"".join(b"%d,1\n" % i for i in range(1_000_001))], {422})
    add(op, "CSV 17 MB (over body limit)", "POST", p, CSV,
        [b"t,angular_velocity\n", b"0,0\n" * (17 * 1024 * 1024 // 4)], {413})
    add(op, "JSON t is a string", "POST", p, JSON, b'{"t":"0,0.01"}', {422})
    add(op, "JSON t null (required)", "POST", p, JSON, b'{"t":null}', {422})
    add(op, "JSON linear_acceleration [[1,2,3]]", "POST", p, JSON,
        b'{"t":[0,0.01],"linear_acceleration":[[1,2,3],[1,2,3]]}', {422})
    add(op, "JSON length mismatch", "POST", p, JSON, b'{"t":[0,0.01,0.02],"angular_velocity":[1,2]}', {422})
    add(op, "JSON times in milliseconds with an acceleration", "POST", p, JSON,
        b'{"t":[0,0.1,0.2,0.3],"linear_acceleration":[0,300,600,0]}', {422})
    add(op, "JSON t: 8M zeros", "POST", p, JSON, [b'{"t":', zeros_8m, b"}"], {422})
    add(op, "JSON unknown field", "POST", p, JSON, b'{"t":[0,0.01],"omega":[1,2]}', {422})
    add(op, "JSON 10000 nested arrays", "POST", p, JSON, b'{"t":' + nested_arrays + b"}", {400, 422})
    add(op, "Content-Type application/xml", "POST", p, {"Content-Type": "application/xml"}, KIN_CSV_OK, {415})

    # ---- POST /v1/fits ------------------------------------------------------
    op, p = "POST /v1/fits", "/v1/fits"
    trial = ("trial", "t1.csv", "text/csv", TRIAL_CSV_OK)
    add(op, "multipart without boundary", "POST", p, {"Content-Type": "multipart/form-data"},
        multipart([trial]), {400})
    add(op, "multipart truncated part", "POST", p, MP, multipart([trial], close=False)[:-40], {400})
    add(op, "multipart wrong boundary", "POST", p,
        {"Content-Type": "multipart/form-data; boundary=other"}, multipart([trial]), {400, 422})
    add(op, "multipart CSV with wrong columns", "POST", p, MP,
        multipart([("trial", "t.csv", "text/csv", b"time,fx,fy,omega\n0,0,0,0\n0.001,1,0,0.1\n")]), {422})
    add(op, "multipart CSV non-numeric", "POST", p, MP,
        multipart([("trial", "t.csv", "text/csv", TRIAL_CSV_OK.replace(b"0.010,", b"ten,", 1))]), {422})
    add(op, "multipart CSV ragged", "POST", p, MP,
        multipart([("trial", "t.csv", "text/csv", TRIAL_CSV_OK + b"0.1,1\n")]), {400, 422})
    add(op, "multipart CSV binary garbage", "POST", p, MP,
        multipart([("trial", "t.csv", "text/csv", garbage)]), {400, 422})
    add(op, "multipart settings not JSON", "POST", p, MP,
        multipart([trial, ("settings", None, "application/json", b"seed=1; generations=3")]), {400})
    add(op, "multipart settings 10000 nested arrays", "POST", p, MP,
        multipart([trial, ("settings", None, "application/json", nested_arrays)]), {400, 422})
    add(op, "multipart settings is an array", "POST", p, MP,
        multipart([trial, ("settings", None, "application/json", b"[1,2]")]), {422})
    add(op, "multipart settings holds trials", "POST", p, MP,
        multipart([trial, ("settings", None, "application/json", b'{"trials":[]}')]), {422})
    add(op, "multipart settings unknown field", "POST", p, MP,
        multipart([trial, ("settings", None, "application/json", b'{"seeed":1}')]), {422})
    add(op, "multipart settings population 2**70", "POST", p, MP,
        multipart([trial, ("settings", None, "application/json",
                           with_value('{"options":{"population":@}}', big))]), {422})
    add(op, "multipart no trial parts", "POST", p, MP,
        multipart([("settings", None, "application/json", b'{"seed":1}')]), {422})
    add(op, "multipart no parts at all", "POST", p, MP, b"--hnBOUNDARY7f3a--\r\n", {422})
    add(op, "multipart unknown part", "POST", p, MP,
        multipart([trial, ("bogus", None, "text/plain", b"hello")]), {422})
    add(op, "multipart 17 MB (over body limit)", "POST", p, MP,
        [b'--hnBOUNDARY7f3a\r\nContent-Disposition: form-data; name="trial"; filename="big.csv"\r\n'
         b"Content-Type: text/csv\r\n\r\nt,force_x,force_y,angular_velocity\n",
         b"0,0,0,0\n" * (17 * 1024 * 1024 // 8), b"\r\n--hnBOUNDARY7f3a--\r\n"], {413})
    fj = fit_json_ok()
    add(op, "JSON trials []", "POST", p, JSON, j({**fj, "trials": []}), {422})
    add(op, "JSON trials null", "POST", p, JSON, j({**fj, "trials": None}), {422})
    add(op, "JSON seed -1", "POST", p, JSON, j({**fj, "seed": -1}), {422})
    add(op, "JSON seed 2**53 (not exact in JavaScript)", "POST", p, JSON, j({**fj, "seed": 2 ** 53}), {422})
    add(op, "JSON seed 2**70", "POST", p, JSON, with_value('{"trials":[],"seed":@}', big), {422})
    add(op, "JSON angular_velocity all zero", "POST", p, JSON,
        j({**fj, "trials": [{**fj["trials"][0], "measured": {"t": [0, 0.001], "angular_velocity": [0, 0]}}]}), {422})
    add(op, "JSON bounds lo > hi", "POST", p, JSON, j({**fj, "bounds": {"k": [10, 1]}}), {422})
    add(op, "JSON measured t: 8M zeros", "POST", p, JSON,
        [b'{"trials":[{"measured":{"angular_velocity":[1],"t":', zeros_8m, b"}}]}"], {422})
    add(op, "JSON random bytes", "POST", p, JSON, garbage, {400})
    add(op, "Content-Type text/plain", "POST", p, {"Content-Type": "text/plain"}, j(fj), {415})

    # ---- GET /v1/jobs ------------------------------------------------------
    op, p = "GET /v1/jobs", "/v1/jobs"
    add(op, "status=bogus&limit=-1", "GET", p + "?status=bogus&limit=-1", expect={422})
    add(op, "limit=0", "GET", p + "?limit=0", expect={422})
    add(op, "limit=1001", "GET", p + "?limit=1001", expect={422})
    add(op, "limit=2**70", "GET", p + "?limit=" + big, expect={422})
    add(op, "limit=abc", "GET", p + "?limit=abc", expect={422})
    add(op, "offset=-5", "GET", p + "?offset=-5", expect={422})
    add(op, "offset=1e400", "GET", p + "?offset=1e400", expect={422})
    add(op, "unknown query parameter", "GET", p + "?sort=asc", expect={422})
    add(op, "status=%FF (invalid UTF-8)", "GET", p + "?status=%FF%FE", expect={422})
    add(op, "wrong method PUT", "PUT", p, JSON, b"{}", {405})

    # ---- GET/DELETE /v1/jobs/{id} ------------------------------------------
    op = "GET /v1/jobs/{id}"
    add(op, "not-a-uuid", "GET", "/v1/jobs/not-a-uuid", expect={404})
    add(op, "random UUID", "GET", f"/v1/jobs/{rand_id}", expect={404})
    add(op, "SQL-ish id", "GET", "/v1/jobs/" + urllib.parse.quote("' OR 1=1 --", safe=""), expect={404})
    add(op, "10 000-char id", "GET", "/v1/jobs/" + "a" * 10000, expect={404, 414})
    add(op, "id %00", "GET", "/v1/jobs/%00", expect={404})
    add(op, "id %FF (invalid UTF-8)", "GET", "/v1/jobs/%FF", expect={400, 404})
    add(op, "wrong method PATCH", "PATCH", f"/v1/jobs/{real}", JSON, b"{}", {405})
    op = "DELETE /v1/jobs/{id}"
    add(op, "not-a-uuid", "DELETE", "/v1/jobs/not-a-uuid", expect={404})
    add(op, "random UUID", "DELETE", f"/v1/jobs/{str(uuid.uuid4())}", expect={404})
    add(op, "already finished job", "DELETE", f"/v1/jobs/{real}", expect={409} if job_id else {404})
    add(op, "id with path traversal", "DELETE", "/v1/jobs/..%2F..%2Fjobs.sqlite3", expect={404})

    # ---- GET /v1/jobs/{id}/result/{file} -----------------------------------
    op = "GET /v1/jobs/{id}/result/{file}"
    add(op, "random UUID", "GET", f"/v1/jobs/{rand_id}/result/fra.npy", expect={404})
    add(op, "not-a-uuid", "GET", "/v1/jobs/not-a-uuid/result/fla.npy", expect={404})
    add(op, "fit job has no .npy (not succeeded/absent)", "GET", f"/v1/jobs/{real}/result/fra.npy",
        expect={404, 409})
    add(op, "unknown file name", "GET", f"/v1/jobs/{real}/result/passwd", expect={404})
    add(op, "file ..%2F..%2Fjobs.sqlite3", "GET", f"/v1/jobs/{real}/result/..%2F..%2Fjobs.sqlite3", expect={404})
    add(op, "id ..%2F..%2F..%2Fetc", "GET", "/v1/jobs/..%2F..%2F..%2Fetc/result/fra.npy", expect={404})
    add(op, "literal ../ segments", "GET", "/v1/jobs/../../etc/result/fra.npy", expect={404})
    add(op, "empty file segment", "GET", f"/v1/jobs/{real}/result/", expect={404})
    add(op, "file fra.npy%00.txt", "GET", f"/v1/jobs/{real}/result/fra.npy%00.txt", expect={404})
    add(op, "file %C0%AF (invalid UTF-8)", "GET", f"/v1/jobs/{real}/result/%C0%AF", expect={400, 404})
    add(op, "wrong method POST", "POST", f"/v1/jobs/{real}/result/fra.npy", JSON, b"{}", {405})

    # ---- system endpoints and presets: wrong methods, bogus paths ----------
    add("GET /healthz", "POST with garbage body", "POST", "/healthz", JSON, garbage, {405})
    add("GET /readyz", "DELETE", "DELETE", "/readyz", expect={405})
    add("GET /metrics", "PUT with garbage body", "PUT", "/metrics", {"Content-Type": "text/plain"}, garbage, {405})
    add("GET /openapi.yaml", "POST", "POST", "/openapi.yaml", JSON, b"{}", {405})
    add("GET /openapi.yaml", "path suffix ..%2F", "GET", "/openapi.yaml%2F..%2F..%2Fetc%2Fpasswd", expect={404})
    add("GET /v1/presets", "POST with a body", "POST", "/v1/presets", JSON, j({"preset": "human"}), {405})
    add("GET /v1/presets", "DELETE", "DELETE", "/v1/presets", expect={405})
    add("GET /v1/presets", "GET with garbage body", "GET", "/v1/presets", JSON, garbage, "any")
    add("(no route)", "unknown route", "GET", "/v1/nope", expect={404})

    # ---- raw socket: malformed HTTP ----------------------------------------
    add("(raw HTTP)", "garbage request line", "RAW", "-", raw=[b"\x16\x03\x01\x00\xa5GARBAGE \xff\xfe / HTTP/9.9\r\n\r\n"])
    add("(raw HTTP)", "header without colon", "RAW", "-",
        raw=[b"GET /healthz HTTP/1.1\r\nHost: x\r\nthis is not a header\r\n\r\n"])
    add("(raw HTTP)", "Content-Length 2**70", "RAW", "-",
        raw=[b"POST /v1/admittance HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
             b"Content-Length: 1180591620717411303424\r\n\r\n{}"])
    add("(raw HTTP)", "chunked with bad chunk size", "RAW", "-",
        raw=[b"POST /v1/admittance HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
             b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\nZZZ\r\n{}\r\n0\r\n\r\n"])
    return C


# --------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------


def served_operations(base):
    """METHOD path-template of every operation in the served openapi.yaml."""
    r = request(base, "GET", "/openapi.yaml")
    if r.status != 200:
        return None
    ops, path, in_paths = set(), None, False
    for line in r.body.decode("utf-8", "replace").splitlines():
        if line.startswith("paths:"):
            in_paths = True
            continue
        if in_paths and line and not line.startswith(" "):
            break
        if not in_paths:
            continue
        m = re.match(r"^  (/\S*):\s*$", line)
        if m:
            path = m.group(1).strip("'\"")
            continue
        m = re.match(r"^    (get|put|post|delete|patch|head|options):\s*$", line)
        if m and path:
            ops.add(f"{m.group(1).upper()} {path}")
    return ops


def alive(base):
    r = request(base, "GET", "/healthz", timeout=TIMEOUT)
    return r.status == 200, r


def make_job(base):
    """Submit a tiny fit, cancel it, wait until finished; its id or None."""
    r = request(base, "POST", "/v1/fits", JSON, j(fit_json_ok()))
    if r.status != 202:
        print(f"note: setup fit job not accepted ({r.status or r.error}); job cases use random ids")
        return None
    try:
        jid = json.loads(r.body)["id"]
    except (ValueError, KeyError, TypeError):
        return None
    request(base, "DELETE", f"/v1/jobs/{jid}")
    deadline = time.time() + 20
    while time.time() < deadline:
        s = request(base, "GET", f"/v1/jobs/{jid}")
        try:
            if json.loads(s.body)["status"] in FINISHED:
                print(f"note: setup fit job {jid} is {json.loads(s.body)['status']}")
                return jid
        except (ValueError, KeyError, TypeError):
            pass
        time.sleep(0.2)
    print(f"note: setup fit job {jid} did not finish in 20 s; job cases use random ids")
    return None


def short(b: bytes, n=300):
    return b[:n].decode("utf-8", "replace")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="e.g. http://127.0.0.1:8080")
    ap.add_argument("--json-out", help="write a JSON summary here")
    a = ap.parse_args(argv)
    base = a.base.rstrip("/")
    u = urllib.parse.urlsplit(base)

    ok, r = alive(base)
    if not ok:
        print(f"server at {base} is not answering /healthz ({r.status or r.error})")
        summary(a, 0, [], False, [])
        return 2
    ops = served_operations(base)
    job_id = make_job(base)
    cases = build_corpus(job_id)

    failed, covered, is_alive, n = [], set(), True, 0
    for i, c in enumerate(cases, 1):
        if c.get("raw"):
            r = exchange(u.hostname, u.port or 80, c["raw"])
        else:
            r = request(base, c["method"], c["path"], c["headers"], c["body"])
        n += 1
        good, why = judge(c, r)
        covered.add(c["op"])
        shown = r.status if r.status is not None else "-"
        path = c["path"] if len(c["path"]) <= 70 else c["path"][:67] + "..."
        print(f"{'PASS' if good else 'FAIL'} {c['method']:6} {path} [{c['name']}] {shown}"
              + ("" if good else f"  -- {why}"))
        if not good:
            failed.append({"case": f"{c['method']} {c['path'][:200]} [{c['name']}]", "status": r.status,
                           "reason": why, "body": short(r.body) if r.body else (r.error or "")})
        c["body"] = None  # let the big bodies go
        if i % 10 == 0 or i == len(cases):
            ok, hr = alive(base)
            if not ok:
                is_alive = False
                print(f"FAIL GET    /healthz [alive after case {i}] {hr.status or '-'} -- {hr.error or ''}")
                failed.append({"case": f"GET /healthz after case {i} ({c['name']})", "status": hr.status,
                               "reason": "server not alive", "body": short(hr.body) or (hr.error or "")})
                break
    # Coverage of the served contract.
    endpoints = sorted(x for x in covered if not x.startswith("("))
    if ops is None:
        print("FAIL GET    /openapi.yaml [coverage] could not read the document")
        failed.append({"case": "coverage", "status": None, "reason": "openapi.yaml unreadable", "body": ""})
    else:
        missing = sorted(ops - covered)
        if missing:
            print("FAIL coverage: operations without a case: " + ", ".join(missing))
            failed.append({"case": "coverage", "status": None,
                           "reason": "uncovered: " + ", ".join(missing), "body": ""})
        else:
            print(f"PASS coverage: all {len(ops)} operations of openapi.yaml have cases")
    summary(a, n, failed, is_alive, endpoints)
    return 0 if not failed and is_alive else 1


def summary(a, n, failed, is_alive, endpoints):
    print(f"bad-input corpus: {n} cases, {len(failed)} failures, server alive: {'yes' if is_alive else 'no'}")
    if a.json_out:
        with open(a.json_out, "w") as f:
            json.dump({"cases": n, "failures": len(failed), "alive": is_alive, "endpoints": endpoints,
                       "failed": failed}, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    sys.exit(main())
