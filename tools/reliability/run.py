#!/usr/bin/env python3
"""Reliability proofs against the real binary, loopback only, bounded in
time and count; writes their figures to docs/reliability.md.

    python3 tools/reliability/run.py --binary target/release/headneck \
        [--out docs/reliability.md] [--only schemathesis,bad_input,load,faults,fuzz,container]

Parts (each starts its own server on an ephemeral port and data directory):

- schemathesis: every operation of the served openapi.yaml with the checks
  not_a_server_error, response_schema_conformance, status_code_conformance
  and content_type_conformance; zero failures.
- bad_input: tools/reliability/bad_input.py (>= 40 cases across every
  endpoint); every case a 4xx problem+json, the server alive after.
- load: wrk at saturation on POST /v1/admittance while fits run, with a
  second wrk measuring GET /healthz latency; zero errors, p99 recorded.
- faults: kill -9 during jobs and a burst of requests, restart on the same
  data directory, every job succeeds; SIGTERM during an in-flight request,
  which completes, exit status 0.
- fuzz: tools/fuzz.sh (cargo-fuzz target fuzz/fuzz_targets/bodies.rs) for
  --fuzz-seconds.
- container: the Dockerfile built and run by a Docker engine
  (tools/reliability/container.py): no build tools in the image, non-root,
  the same program, the README's `docker run` with volume, port and token,
  SIGTERM, a job kept across containers, the HEALTHCHECK.

Exit status 0 only when every part passed. Python standard library only
(schemathesis, wrk and docker are external commands).
"""

import argparse
import http.client
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def http_request(port, method, path, body=None, headers=None, timeout=60):
    """One request to 127.0.0.1:`port` (a dict or list body as JSON):
    status, body bytes, content type."""
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    h = {"Content-Type": "application/json"}
    h.update(headers or {})
    data = json.dumps(body).encode() if isinstance(body, (dict, list)) else body
    c.request(method, path, body=data, headers=h)
    r = c.getresponse()
    out = r.status, r.read(), r.getheader("content-type")
    c.close()
    return out


class Server:
    """A headneck process on 127.0.0.1:<ephemeral>."""

    def __init__(self, binary, data_dir, extra=()):
        self.binary, self.data_dir, self.extra = binary, data_dir, list(extra)
        self.proc = None
        self.port = None
        self.start()

    def start(self):
        self.proc = subprocess.Popen(
            [self.binary, "--addr", "127.0.0.1:0", "--data-dir", self.data_dir] + self.extra,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        deadline = time.time() + 30
        while time.time() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            m = re.search(r"listening on http://127\.0\.0\.1:(\d+)", line)
            if m:
                self.port = int(m.group(1))
                threading.Thread(target=self._drain, daemon=True).start()
                return
        raise RuntimeError("server did not announce its address")

    def _drain(self):
        for _ in self.proc.stdout:
            pass

    @property
    def base(self):
        return f"http://127.0.0.1:{self.port}"

    def request(self, method, path, body=None, headers=None, timeout=60):
        status, data, _ = http_request(self.port, method, path, body, headers, timeout)
        return status, data

    def kill9(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=30)

    def term(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=60)

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=30)


def synthetic_fit(server, peak, seed):
    """A laboratory-sized fit (three 0.5 s trials at 2 kHz, as in the
    paper) of subject 2 tensed, from simulations the service runs."""
    trials = []
    for k, p in enumerate([peak, peak + 25, peak + 50]):
        force = {"type": "half_sine", "peak": p, "duration": 0.06 + 0.01 * k}
        st, body = server.request(
            "POST",
            "/v1/simulations",
            {
                "joints": {"subject": 2, "activation": 1},
                "force": force,
                "duration": 0.5,
                "sample_rate": 2000,
            },
        )
        assert st == 200, body[:300]
        sim = json.loads(body)
        trials.append({"force": force, "measured": {"t": sim["t"], "angular_velocity": sim["angular_velocity"]}})
    return {"trials": trials, "seed": seed}


def wait_jobs(server, ids, timeout):
    deadline = time.time() + timeout
    status = {}
    while time.time() < deadline:
        status = {}
        for i in ids:
            st, body = server.request("GET", f"/v1/jobs/{i}")
            status[i] = json.loads(body)["status"] if st == 200 else f"http {st}"
        if all(s in ("succeeded", "failed", "cancelled") for s in status.values()):
            break
        time.sleep(0.3)
    return status


# ---------------------------------------------------------------- parts


def part_schemathesis(args, report):
    st_bin = shutil.which("schemathesis") or shutil.which("st")
    if not st_bin:
        raise RuntimeError("schemathesis is not installed (pip install schemathesis)")
    version = subprocess.run([st_bin, "--version"], capture_output=True, text=True).stdout.strip()
    d = tempfile.mkdtemp(prefix="headneck-st-")
    s = Server(args.binary, d, ["--max-sim-seconds", "2", "--request-timeout-s", "20"])
    try:
        cmd = [
            st_bin, "run", f"{s.base}/openapi.yaml",
            "--checks", "not_a_server_error,response_schema_conformance,"
            "status_code_conformance,content_type_conformance",
            # One worker: with two, schemathesis's threads call ast.parse
            # at once (hypothesis describing filter lambdas), and CPython
            # 3.11.7 (this machine's) races on the AST constructor's depth
            # counter, crashing the run with "SystemError: AST constructor
            # recursion depth mismatch" (CPython gh-106905, fixed in later
            # releases). It crashed one run, in its coverage phase, after
            # 16 539 cases had passed.
            "--max-examples", str(args.examples), "--seed", "1", "--workers", "1",
            "--request-timeout", "30", "--no-color", "--max-time", str(args.schemathesis_seconds),
        ]
        t0 = time.time()
        # In the scratch directory: schemathesis keeps a cache in its cwd.
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=d)
        elapsed = time.time() - t0
        out = p.stdout + p.stderr
        alive = s.request("GET", "/healthz")[0] == 200
    finally:
        s.stop()
        shutil.rmtree(d, ignore_errors=True)
    m = re.search(r"(\d+) generated", out)
    generated = int(m.group(1)) if m else None
    m = re.search(r"Tested: (\d+)", out)
    tested = int(m.group(1)) if m else None
    m = re.search(r"Selected: \d+/(\d+)", out)
    total = int(m.group(1)) if m else None
    m = re.search(r"=+ (?:(\d+) failures?)?.*in [\d.]+s", out)
    failures = 0 if p.returncode == 0 else (int(m.group(1)) if m and m.group(1) else None)
    # Every operation reached: a budget that ran out first (a slow
    # machine) would pass on the operations it got to.
    ok = p.returncode == 0 and alive and tested is not None and tested == total
    if not ok:
        print(out[-6000:])
    report.append(
        {
            "part": "schemathesis",
            "ok": ok,
            "lines": [
                f"`{version}`, checks not_a_server_error, response_schema_conformance, "
                f"status_code_conformance, content_type_conformance; seed 1, "
                f"{args.examples} examples per operation, 1 worker, a {args.schemathesis_seconds} s budget.",
                f"Operations tested: {tested} of {total}; test cases generated: {generated}; "
                f"failures: {failures}; server alive after: {'yes' if alive else 'no'}; "
                f"{elapsed:.0f} s.",
            ],
        }
    )
    return ok


def part_bad_input(args, report):
    d = tempfile.mkdtemp(prefix="headneck-bi-")
    s = Server(args.binary, d)
    out_json = os.path.join(d, "bad_input.json")
    try:
        t0 = time.time()
        p = subprocess.run(
            [sys.executable, os.path.join(HERE, "bad_input.py"), "--base", s.base, "--json-out", out_json],
            capture_output=True, text=True, timeout=900,
        )
        elapsed = time.time() - t0
        res = json.load(open(out_json)) if os.path.exists(out_json) else {}
        alive = s.request("GET", "/healthz")[0] == 200
    finally:
        s.stop()
        shutil.rmtree(d, ignore_errors=True)
    ok = p.returncode == 0 and alive and res.get("failures") == 0
    if not ok:
        print(p.stdout[-6000:], p.stderr[-2000:])
    report.append(
        {
            "part": "bad_input",
            "ok": ok,
            "lines": [
                f"Cases: {res.get('cases')} across {len(res.get('endpoints', []))} operations "
                f"(binary garbage, invalid UTF-8, deep nesting, huge numbers and arrays, wrong "
                f"types, NaN-like strings, malformed JSON, CSV and multipart, bad query and path "
                f"parameters, raw malformed HTTP); failures (not a 4xx problem+json): "
                f"{res.get('failures')}; server alive after: {'yes' if alive else 'no'}; "
                f"{elapsed:.0f} s.",
            ],
        }
    )
    return ok


def parse_wrk(text):
    def lat(p):
        m = re.search(rf"^\s+{p}%\s+([\d.]+)(us|ms|s)\s*$", text, re.M)
        if not m:
            return None
        v, u = float(m.group(1)), m.group(2)
        return v * {"us": 1e-3, "ms": 1.0, "s": 1e3}[u]

    def num(pattern):
        m = re.search(pattern, text)
        return m

    reqs = num(r"(\d+) requests in ([\d.]+)(s|m)")
    non2xx = num(r"Non-2xx or 3xx responses: (\d+)")
    sock = num(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)")
    rps = num(r"Requests/sec:\s+([\d.]+)")
    return {
        "requests": int(reqs.group(1)) if reqs else 0,
        "rps": float(rps.group(1)) if rps else 0.0,
        "non2xx": int(non2xx.group(1)) if non2xx else 0,
        "socket_errors": sum(int(x) for x in sock.groups()) if sock else 0,
        "p50_ms": lat(50),
        "p99_ms": lat(99),
    }


def part_load(args, report):
    wrk = shutil.which("wrk")
    if not wrk:
        raise RuntimeError("wrk is not installed (apt-get install wrk)")
    d = tempfile.mkdtemp(prefix="headneck-load-")
    s = Server(args.binary, d)
    lua = os.path.join(d, "admittance.lua")
    cases = [
        {"configuration": {"c7_deg": c7, "oc_deg": oc}, "point": {"landmark": "chin"}}
        for c7 in range(-10, 11, 5)
        for oc in range(-10, 11, 5)
    ]
    body = json.dumps({"cases": cases})
    with open(lua, "w") as f:
        f.write(
            'wrk.method = "POST"\n'
            f"wrk.body = {json.dumps(body)}\n"
            'wrk.headers["Content-Type"] = "application/json"\n'
        )
    try:
        fits = [synthetic_fit(s, 150 + 10 * k, k + 1) for k in range(4)]
        ids = []
        for f in fits:
            st, b = s.request("POST", "/v1/fits", f)
            assert st == 202, b[:300]
            ids.append(json.loads(b)["id"])
        secs = args.load_seconds
        load = subprocess.Popen(
            [wrk, "-t", "2", "-c", "32", "-d", f"{secs}s", "--latency", "-s", lua, f"{s.base}/v1/admittance"],
            stdout=subprocess.PIPE, text=True,
        )
        time.sleep(0.5)
        health = subprocess.run(
            [wrk, "-t", "1", "-c", "1", "-d", f"{secs - 1}s", "--latency", f"{s.base}/healthz"],
            capture_output=True, text=True, timeout=secs + 60,
        )
        load_out = load.communicate(timeout=secs + 60)[0]
        status = wait_jobs(s, ids, 300)
        alive = s.request("GET", "/healthz")[0] == 200
    finally:
        s.stop()
        shutil.rmtree(d, ignore_errors=True)
    a, h = parse_wrk(load_out), parse_wrk(health.stdout)
    fits_ok = all(v == "succeeded" for v in status.values())
    ok = (
        a["requests"] > 0 and a["non2xx"] == 0 and a["socket_errors"] == 0
        and h["requests"] > 0 and h["non2xx"] == 0 and h["socket_errors"] == 0
        and fits_ok and alive
    )
    if not ok:
        print(load_out, health.stdout, status)
    report.append(
        {
            "part": "load",
            "ok": ok,
            "lines": [
                f"`wrk -t2 -c32 -d{secs}s` on `POST /v1/admittance` (25 cases per request, the chin, "
                f"C7 × OC over ±10°) while 4 fits ran on the 2 job workers; at the same time "
                f"`wrk -t1 -c1` on `GET /healthz`.",
                f"Admittance: {a['requests']} requests, {a['rps']:.0f} req/s, "
                f"p50 {a['p50_ms']} ms, p99 {a['p99_ms']} ms, errors: "
                f"{a['non2xx']} non-2xx, {a['socket_errors']} socket.",
                f"Health: {h['requests']} requests, p50 {h['p50_ms']} ms, **p99 {h['p99_ms']} ms**, "
                f"errors: {h['non2xx']} non-2xx, {h['socket_errors']} socket.",
                f"Fits: {sum(v == 'succeeded' for v in status.values())} of {len(status)} succeeded.",
            ],
        }
    )
    return ok


def part_faults(args, report):
    lines = []
    ok = True
    # 1. kill -9 during jobs and a burst of requests.
    d = tempfile.mkdtemp(prefix="headneck-fault-")
    s = Server(args.binary, d, ["--workers", "1"])
    try:
        fits = [synthetic_fit(s, 150 + 10 * k, k + 1) for k in range(3)]
        # The first runs for seconds (the default fit takes ~0.65 s), so the
        # kill lands while it runs; the check below shows it did.
        fits[0]["options"] = {"population": 64, "generations": 100}
        ids = []
        for f in fits:
            st, b = s.request("POST", "/v1/fits", f)
            assert st == 202, b[:300]
            ids.append(json.loads(b)["id"])
        burst = {"ok": 0, "other": 0}
        stop = threading.Event()

        def hammer():
            body = {"cases": [{"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}}]}
            while not stop.is_set():
                try:
                    st, _ = s.request("POST", "/v1/admittance", body, timeout=5)
                    burst["ok" if st == 200 else "other"] += 1
                except Exception:
                    burst["other"] += 1  # connection refused/reset after the kill

        threads = [threading.Thread(target=hammer) for _ in range(4)]
        for t in threads:
            t.start()
        # Kill while the first fit runs and the others wait.
        deadline = time.time() + 30
        while time.time() < deadline:
            st, b = s.request("GET", f"/v1/jobs/{ids[0]}")
            if json.loads(b)["status"] == "running":
                break
            time.sleep(0.05)
        time.sleep(0.2)
        s.kill9()
        stop.set()
        for t in threads:
            t.join()
        s.start()
        status = wait_jobs(s, ids, 300)
        done = sum(v == "succeeded" for v in status.values())
        st, b = s.request("GET", f"/v1/jobs/{ids[0]}")
        attempts = json.loads(b).get("attempts") if st == 200 else None
        # Two attempts: the kill did interrupt it, and the restart re-ran it.
        good = done == len(ids) and attempts == 2
        ok &= good
        lines.append(
            f"kill -9 while fit 1 of {len(ids)} ran (the others queued) and 4 clients sent "
            f"admittance requests ({burst['ok']} answered 200 before the kill); restart on the "
            f"same data directory: {done} of {len(ids)} fits succeeded, fit 1 on its attempt "
            f"{attempts} (interrupted by the kill, re-run after the restart)"
            + ("." if good else f" — FAILED: {status}")
        )
    finally:
        s.stop()
        shutil.rmtree(d, ignore_errors=True)
    # 2. SIGTERM during an in-flight request.
    d = tempfile.mkdtemp(prefix="headneck-term-")
    s = Server(
        args.binary,
        d,
        ["--max-integrator-steps", "100000000", "--max-sim-seconds", "120", "--shutdown-timeout-s", "120"],
    )
    try:
        result = {}

        def slow():
            try:
                result["status"], result["body"] = s.request(
                    "POST",
                    "/v1/simulations",
                    {
                        # An undamped neck rings for the whole 3·10⁴ s:
                        # ~10⁷ steps, some 2.5 s of work (0.8 s at 10⁴ s),
                        # so it is in flight at the signal, 0.5 s in.
                        "joints": {"k_c7": 20, "k_oc": 30, "b_c7": 0, "b_oc": 0},
                        "force": {"type": "half_sine", "peak": 150, "duration": 0.05},
                        "duration": 30000,
                        "sample_rate": 1,
                    },
                    timeout=120,
                )
            except Exception as e:  # noqa: BLE001
                result["error"] = repr(e)

        t = threading.Thread(target=slow)
        t0 = time.time()
        t.start()
        time.sleep(0.5)
        in_flight = t.is_alive()
        code = s.term()
        t.join(timeout=120)
        took = time.time() - t0
        good = in_flight and result.get("status") == 200 and code == 0
        ok &= good
        lines.append(
            f"SIGTERM 0.5 s into a simulation request (3·10⁴ s of an undamped neck, "
            f"{'still' if in_flight else 'NOT'} in flight at the signal): the request completed "
            f"with {result.get('status', result.get('error'))} after {took:.1f} s, then the "
            f"process exited with status {code}" + ("." if good else " — FAILED")
        )
    finally:
        s.stop()
        shutil.rmtree(d, ignore_errors=True)
    report.append({"part": "faults", "ok": ok, "lines": lines})
    return ok


def part_fuzz(args, report):
    if not shutil.which("cargo-fuzz"):
        raise RuntimeError("cargo-fuzz is not installed (cargo install cargo-fuzz --locked)")
    t0 = time.time()
    p = subprocess.run(
        [os.path.join(ROOT, "tools", "fuzz.sh"), str(args.fuzz_seconds)],
        capture_output=True, text=True, timeout=args.fuzz_seconds + 1200,
    )
    elapsed = time.time() - t0
    out = p.stdout + p.stderr
    m = re.search(r"Done (\d+) runs in (\d+) second", out)
    runs = int(m.group(1)) if m else None
    if runs is None:
        # Stopped early: the last status line holds the count so far.
        counts = re.findall(r"^#(\d+)\s", out, re.M)
        runs = int(counts[-1]) if counts else 0
    ok = p.returncode == 0 and m is not None
    kind = "timeout" if "libFuzzer: timeout" in out else "crash"
    if not ok:
        print(out[-6000:])
    report.append(
        {
            "part": "fuzz",
            "ok": ok,
            "lines": [
                f"`tools/fuzz.sh {args.fuzz_seconds}`: libFuzzer (cargo-fuzz, no sanitizer) on "
                f"`fuzz/fuzz_targets/bodies.rs` — every JSON, CSV and multipart body parser and "
                f"its validation through the router, from {len(os.listdir(os.path.join(ROOT, 'fuzz', 'seeds', 'bodies')))} seeds: "
                + (f"{runs} inputs in {args.fuzz_seconds} s, " if ok else f"stopped after {runs} inputs, ")
                + ("no crash (no panic, no 5xx, every 4xx a problem+json, no input over 10 s)" if ok
                   else f"{kind.upper()} — see fuzz/artifacts/bodies/")
                + f"; {elapsed:.0f} s with the build.",
                "Found so far: the harness's own missing timer runtime; and, in CI, a 10 s "
                "timeout on a 20-cell sweep that waited behind the generations of fits the fuzzer "
                "had queued, in the shared rayon pool (jobs now have their own rayon threads; "
                "regression test `jobs::worker::tests::job_parallelism_stays_off_the_global_rayon_pool`, "
                "input kept as seed `fuzz/seeds/bodies/sweep-behind-fits`). `tests/fuzz_inputs.rs` adds "
                "a deterministic 15 000-body mutation loop to every `cargo test`.",
            ],
        }
    )
    return ok


def part_container(args, report):
    sys.path.insert(0, HERE)
    import container

    return container.part_container(args, report, Server, http_request, synthetic_fit, wait_jobs)


PARTS = {
    "schemathesis": part_schemathesis,
    "bad_input": part_bad_input,
    "load": part_load,
    "faults": part_faults,
    "fuzz": part_fuzz,
    "container": part_container,
}


def write_report(path, report, args):
    titles = {
        "schemathesis": "Schema-driven fuzzing (schemathesis)",
        "bad_input": "Bad-input corpus",
        "load": "Load while fits run",
        "faults": "Faults",
        "fuzz": "Fuzzing (cargo fuzz)",
        "container": "Container (Dockerfile)",
    }
    out = [
        "# Reliability",
        "",
        "Written by `python3 tools/reliability/run.py` (run by `.ci/run` after the tests),",
        "not by hand: each figure below is what the last run measured, on loopback, against",
        f"the release binary, on a machine with {os.cpu_count()} cores.",
        "",
    ]
    for r in report:
        out += [f"## {titles[r['part']]}: {'passed' if r['ok'] else 'FAILED'}", ""]
        out += [line if line.startswith("  - ") else f"- {line}" for line in r["lines"]]
        out.append("")
    with open(path, "w") as f:
        f.write("\n".join(out))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "headneck"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "reliability.md"))
    ap.add_argument("--only", default=",".join(PARTS))
    ap.add_argument("--examples", type=int, default=25)
    ap.add_argument("--schemathesis-seconds", type=int, default=240)
    ap.add_argument("--load-seconds", type=int, default=10)
    ap.add_argument("--fuzz-seconds", type=int, default=60)
    args = ap.parse_args()
    report, ok = [], True
    for name in args.only.split(","):
        t0 = time.time()
        try:
            good = PARTS[name](args, report)
        except Exception as e:  # noqa: BLE001
            report.append({"part": name, "ok": False, "lines": [f"error: {e!r}"]})
            good = False
        print(f"== {name}: {'passed' if good else 'FAILED'} ({time.time() - t0:.0f} s)", flush=True)
        ok &= good
    write_report(args.out, report, args)
    print(open(args.out).read())
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
