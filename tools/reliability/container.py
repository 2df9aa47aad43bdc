"""The container part of tools/reliability/run.py: the repository's
Dockerfile built and run by a real Docker engine, loopback only.

What it proves, each a check that fails the part:

- the Dockerfile builds (its multi-stage release build, unchanged but for
  the base-image build arguments when Docker Hub is out of reach);
- the image carries no build tools (cargo, rustc, gcc, cc, ld, make) and
  runs as the non-root user 10001;
- it is the same program: `headneck openapi` inside the image prints the
  repository's openapi.yaml, and an admittance request answers the same
  bytes as the binary under test outside it;
- the README's `docker run` (port, volume, token) works: /readyz and
  /healthz open,
  /v1/* 401 problem+json without the token and 200 with it, the token
  never in the logs;
- `docker stop` (SIGTERM) exits 0; a job submitted to one container is
  found, succeeded with the same result, by a new container on the same
  volume; the image's HEALTHCHECK reports healthy.

The engine: `docker info` must answer; where it does not and the machine
has none, Debian's docker.io is installed and dockerd started (what
.ci/run's machine needs). Base images: the official ones when
`docker pull` reaches Docker Hub; otherwise stand-ins built here —
Debian bookworm from debootstrap (Debian's archive) and, on it, rustup's
toolchain as the official rust image lays it out
(tools/container/rust-standin.Dockerfile). The report says which.
"""

import glob
import json
import os
import shutil
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

OFFICIAL = {"build": "rust:1-slim-bookworm", "runtime": "debian:bookworm-slim"}
STANDIN = {
    "build": "headneck-standin/rust:1-slim-bookworm",
    "runtime": "headneck-standin/debian:bookworm-slim",
}
IMAGE = "headneck:reliability"
TOKEN = "container-check-7f3a91"


def sh(cmd, timeout=600, check=True, input=None):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, input=input)
    if check and p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}: {(p.stdout + p.stderr)[-2000:]}")
    return p


def docker(*args, timeout=600, check=True):
    return sh(["docker", *args], timeout=timeout, check=check)


def engine_ready():
    return shutil.which("docker") and sh(["docker", "info"], timeout=30, check=False).returncode == 0


def apt_install(*packages):
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for attempt in range(2):
        if attempt:
            subprocess.run(["apt-get", "update", "-q"], capture_output=True, env=env, timeout=600)
        p = subprocess.run(["apt-get", "install", "-y", "-q", *packages], capture_output=True, text=True,
                           env=env, timeout=900)
        if p.returncode == 0:
            return
    raise RuntimeError(f"apt-get install {' '.join(packages)} failed: {p.stdout[-1000:]}{p.stderr[-1000:]}")


def ensure_engine(lines):
    if engine_ready():
        lines.append("Docker engine: already running.")
        return
    if not shutil.which("dockerd"):
        apt_install("docker.io")
    log = open(os.path.join(tempfile.gettempdir(), "headneck-dockerd.log"), "ab")
    subprocess.Popen(["dockerd"], stdout=log, stderr=log, start_new_session=True)
    deadline = time.time() + 90
    while time.time() < deadline and not engine_ready():
        time.sleep(1)
    if not engine_ready():
        raise RuntimeError("dockerd did not answer within 90 s")
    lines.append("Docker engine: none was running; started `dockerd` (Debian's docker.io).")


def image_present(name):
    return docker("image", "inspect", name, check=False, timeout=30).returncode == 0


def build_standins(lines):
    t0 = time.time()
    built = []
    if not image_present(STANDIN["runtime"]):
        built.append("Debian bookworm from debootstrap")
        if not shutil.which("debootstrap"):
            apt_install("debootstrap")
        root = tempfile.mkdtemp(prefix="headneck-bookworm-")
        try:
            sh(["debootstrap", "--variant=minbase", "bookworm", root, "http://deb.debian.org/debian"],
               timeout=1200)
            # As slim as the official image: no package caches, docs or manuals.
            for pattern in ("var/cache/apt/archives/*.deb", "var/lib/apt/lists/*", "usr/share/doc/*",
                            "usr/share/man/*", "usr/share/info/*"):
                for path in glob.glob(os.path.join(root, pattern)):
                    shutil.rmtree(path) if os.path.isdir(path) and not os.path.islink(path) else os.remove(path)
            tar = subprocess.Popen(["tar", "-C", root, "-c", "."], stdout=subprocess.PIPE)
            p = subprocess.run(
                ["docker", "import",
                 "--change", "ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin",
                 "--change", 'CMD ["bash"]', "-", STANDIN["runtime"]],
                stdin=tar.stdout, capture_output=True, text=True, timeout=600,
            )
            tar.wait()
            if p.returncode != 0:
                raise RuntimeError(f"docker import failed: {p.stderr[-1000:]}")
        finally:
            shutil.rmtree(root, ignore_errors=True)
    if not image_present(STANDIN["build"]):
        ctx = tempfile.mkdtemp(prefix="headneck-rust-standin-")
        rustc = sh(["rustc", "--version"]).stdout.split()[1]
        built.append(f"on it Rust {rustc} from rustup laid out as the official `rust:1-slim-bookworm` "
                     "(`tools/container/rust-standin.Dockerfile`)")
        try:
            shutil.copy(os.path.join(ROOT, "tools", "container", "rust-standin.Dockerfile"),
                        os.path.join(ctx, "Dockerfile"))
            os.mkdir(os.path.join(ctx, "extra-ca"))
            for crt in glob.glob("/usr/local/share/ca-certificates/*.crt"):
                shutil.copy(crt, os.path.join(ctx, "extra-ca"))
            docker("build", "-q", "--build-arg", f"BASE={STANDIN['runtime']}",
                   "--build-arg", f"RUST_VERSION={rustc}", "-t", STANDIN["build"], ctx, timeout=1800)
        finally:
            shutil.rmtree(ctx, ignore_errors=True)
    lines.append(
        "Base images: Docker Hub is out of reach here, so stand-ins: "
        + (f"built {' and '.join(built)} ({time.time() - t0:.0f} s)" if built
           else "both already on this machine (built by an earlier run)")
        + ". The Dockerfile is the repository's, with `--build-arg BUILD_IMAGE=… RUNTIME_IMAGE=…` naming them."
    )


class Remote:
    """run.py's `http_request` to a published container port, the token
    sent unless told not to; keeps the last answer's content type."""

    def __init__(self, http_request, port, token):
        self.http, self.port, self.token = http_request, port, token
        self.last_type = None

    def request(self, method, path, body=None, headers=None, timeout=60, auth=True):
        h = {"Authorization": f"Bearer {self.token}"} if auth else {}
        h.update(headers or {})
        status, data, self.last_type = self.http(self.port, method, path, body, h, timeout)
        return status, data


def run_container(http_request, volume):
    """The README's `docker run`, with the port on loopback and ephemeral."""
    cid = docker("run", "-d", "-p", "127.0.0.1::8080", "-v", f"{volume}:/data",
                 "-e", f"HEADNECK_API_TOKEN={TOKEN}", IMAGE).stdout.strip()
    port = None
    deadline = time.time() + 30
    while time.time() < deadline:
        out = docker("port", cid, "8080", check=False).stdout.strip().splitlines()
        if out:
            port = int(out[0].rsplit(":", 1)[1])
            remote = Remote(http_request, port, TOKEN)
            try:
                # Ready (its job store open: until then /healthz answers
                # 200 and the rest 503), and alive.
                st, _ = remote.request("GET", "/readyz", auth=False, timeout=5)
                if st == 200:
                    st, _ = remote.request("GET", "/healthz", auth=False, timeout=5)
                if st == 200:
                    return cid, remote
            except OSError:
                pass
        time.sleep(0.2)
    raise RuntimeError(f"container {cid[:12]} was not ready (/readyz, /healthz) within 30 s: "
                       + docker("logs", cid, check=False).stderr[-1500:])


ADMITTANCE = {"cases": [
    {"configuration": {"c7_deg": 0, "oc_deg": 0}, "point": {"landmark": "com"}},
    {"configuration": {"c7_deg": 10, "oc_deg": -20}, "point": {"x": 0.09, "y": -0.07}, "direction": [-1, 0]},
]}


def part_container(args, report, Server, http_request, synthetic_fit, wait_jobs):
    lines, ok = [], True
    checks = []

    def check(name, good, detail=""):
        nonlocal ok
        ok &= bool(good)
        checks.append(f"{name}: {'yes' if good else 'NO'}{(' — ' + detail) if detail else ''}")

    ensure_engine(lines)
    lines.append("Engine: Docker " + docker("version", "-f", "{{.Server.Version}}").stdout.strip() + ".")
    bases = OFFICIAL
    pulled = all(image_present(n) or docker("pull", "-q", n, check=False, timeout=300).returncode == 0
                 for n in OFFICIAL.values())
    if pulled:
        lines.append("Base images: the official `rust:1-slim-bookworm` and `debian:bookworm-slim`.")
    else:
        build_standins(lines)
        bases = STANDIN

    t0 = time.time()
    docker("build", "-q", "--build-arg", f"BUILD_IMAGE={bases['build']}",
           "--build-arg", f"RUNTIME_IMAGE={bases['runtime']}", "-t", IMAGE, ROOT, timeout=3600)
    built = time.time() - t0
    size = int(docker("image", "inspect", "-f", "{{.Size}}", IMAGE).stdout.strip())
    lines.append(f"`docker build` of the repository's Dockerfile: {built:.0f} s; image {size / 1e6:.0f} MB.")
    docker("image", "prune", "-f", check=False)  # the build stage's dangling layers

    tools = docker("run", "--rm", "--entrypoint", "sh", IMAGE, "-c",
                   "for c in cargo rustc gcc cc ld make rustup curl; do command -v $c; done; true").stdout.split()
    check("no build tools in the image (cargo, rustc, gcc, cc, ld, make, rustup), nor curl", not tools,
          " ".join(tools))
    uid = docker("run", "--rm", "--entrypoint", "id", IMAGE, "-u").stdout.strip()
    check("runs as the non-root user", uid == "10001", f"uid {uid}")
    spec = docker("run", "--rm", IMAGE, "openapi").stdout
    check("`headneck openapi` in the image is the repository's openapi.yaml",
          spec == open(os.path.join(ROOT, "openapi.yaml")).read())

    volume = f"headneck-reliability-{os.getpid()}"
    cids = []
    outside = tempfile.mkdtemp(prefix="headneck-container-")
    host = Server(args.binary, outside)
    try:
        cid, r = run_container(http_request, volume)
        cids.append(cid)
        st, body = r.request("POST", "/v1/admittance", ADMITTANCE, auth=False)
        check("/v1/* without the token: 401 problem+json", st == 401 and r.last_type == "application/problem+json",
              f"{st} {r.last_type}")
        st, _ = r.request("POST", "/v1/admittance", ADMITTANCE, headers={"Authorization": "Bearer nope"})
        check("/v1/* with a wrong token: 401", st == 401, str(st))
        st, inside = r.request("POST", "/v1/admittance", ADMITTANCE)
        hst, there = host.request("POST", "/v1/admittance", ADMITTANCE)
        check("/v1/admittance with the token: 200, the same bytes as the binary outside the container",
              st == 200 and hst == 200 and inside == there, f"{st}/{hst}, {len(inside)} bytes")

        fit = synthetic_fit(r, 160, 7)
        st, b = r.request("POST", "/v1/fits", fit)
        assert st == 202, b[:300]
        job = json.loads(b)["id"]
        status = wait_jobs(r, [job], 300)[job]
        _, first = r.request("GET", f"/v1/jobs/{job}")
        check("a fit job runs in the container", status == "succeeded", status)

        t1 = time.time()
        docker("stop", "-t", "30", cid)
        code = docker("inspect", "-f", "{{.State.ExitCode}}", cid).stdout.strip()
        check("`docker stop` (SIGTERM): exit status 0", code == "0", f"{code} after {time.time() - t1:.1f} s")
        p = docker("logs", cid)
        logs = p.stdout + p.stderr
        # (Its requests, the 401s among them, are logged: an empty log
        # would prove nothing.)
        lines_logged = len(logs.splitlines())
        check("the token never in the logs, which hold the requests", TOKEN not in logs and lines_logged > 4,
              f"{lines_logged} log lines")

        cid2, r2 = run_container(http_request, volume)
        cids.append(cid2)
        st, again = r2.request("GET", f"/v1/jobs/{job}")
        check("a new container on the same volume has the job, with the same result",
              st == 200 and json.loads(again) == json.loads(first), str(st))
        health, t2 = "", time.time()
        while time.time() - t2 < 60:
            health = docker("inspect", "-f", "{{.State.Health.Status}}", cid2).stdout.strip()
            if health == "healthy":
                break
            time.sleep(1)
        check("HEALTHCHECK (`headneck healthcheck`)", health == "healthy", f"{health} after {time.time() - t2:.0f} s")
    finally:
        host.stop()
        shutil.rmtree(outside, ignore_errors=True)
        for c in cids:
            docker("rm", "-f", c, check=False)
        docker("volume", "rm", "-f", volume, check=False)

    lines.append(
        "Checked, running it as the README says (`docker run -p … -v …:/data -e HEADNECK_API_TOKEN=… "
        "headneck`, the port on 127.0.0.1):"
    )
    lines += [f"  - {c}" for c in checks]
    report.append({"part": "container", "ok": ok, "lines": lines})
    return ok
