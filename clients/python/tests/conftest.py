"""Fixtures: a private iceoryx2 namespace per test module and real ``ikd serve`` processes in it.

The namespace is built as the Rust tests build theirs (``ikd_client::Namespace``): a config
file with a unique ``prefix`` and its own ``root-path``, handed to the server
(``--iceoryx-config``) and loaded by the Python client (``config=``), so parallel runs and
any other ikd server on the machine never see each other. Every wait is bounded and every
spawned server is killed in teardown.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Sequence

import pytest

import ikd

REPO = Path(__file__).resolve().parents[3]
IKD = Path(os.environ.get("IKD_BIN", REPO / "target" / "debug" / "ikd"))
SHM_DIR = Path("/dev/shm")
#: A debug-build server loads its profiles in well under a second; this is the outer bound.
START_TIMEOUT = 30.0

#: The TR400 start of the paper's experiment and its commanded step, one 100 Hz period.
TR400_Q0 = [0.0, -0.1, 0.1, -0.1, math.pi / 2 - 0.4]
TR400_DX = [0.0, 0.0, 0.0, 0.07 * 0.01, 0.17 * 0.01]
#: Instances every module's server runs: two arms on one profile, the six-joint robot and a
#: redundant seven-joint arm.
INSTANCES = {"tr400": "tr400", "left": "tr400", "irb": "irb2000", "panda": "panda"}

_ids = itertools.count()


class Namespace:
    """A unique iceoryx2 prefix and root directory, described by a config file."""

    def __init__(self) -> None:
        label = f"ikdpy{os.getpid()}x{next(_ids)}"
        self.prefix = f"{label}_"
        # On tmpfs where there is one: iceoryx2 writes and fsyncs a file in the root for
        # every service opened and port created, slow on a disk-backed /tmp.
        parent = SHM_DIR if SHM_DIR.is_dir() and os.access(SHM_DIR, os.W_OK) else None
        self.dir = Path(tempfile.mkdtemp(prefix=f"{label}-", dir=parent))
        self.config = str(self.dir / "iceoryx2.toml")
        Path(self.config).write_text(
            f'[global]\nroot-path = "{self.dir}/"\nprefix = "{self.prefix}"\n'
        )

    def remove(self) -> None:
        for entry in SHM_DIR.glob(f"{self.prefix}*"):
            entry.unlink(missing_ok=True)
        shutil.rmtree(self.dir, ignore_errors=True)


class Server:
    """One ``ikd serve`` process serving ``instances`` (name → profile) in a namespace."""

    def __init__(
        self, namespace: Namespace, instances: dict[str, str], options: Sequence[str] = ()
    ) -> None:
        self.namespace = namespace
        self.instances = instances
        #: Further ``ikd serve`` flags.
        self.options = list(options)
        self.process: subprocess.Popen | None = None
        self.log = namespace.dir / "serve.log"

    def start(self) -> Server:
        args = [str(IKD), "serve", "--iceoryx-config", self.namespace.config]
        args += ["--summary-secs", "3600", *self.options]
        for name, profile in self.instances.items():
            args += ["--instance", f"{name}={profile}"]
        with open(self.log, "ab") as log:
            self.process = subprocess.Popen(args, cwd=REPO, stdout=log, stderr=log)
        self.wait_ready()
        return self

    def wait_ready(self) -> None:
        """Returns once discovery lists every instance (the services exist and are served)."""
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                pytest.fail(f"ikd serve exited with {self.process.returncode}: {self.log_text()}")
            try:
                served = {d.name for d in ikd.list_instances(self.namespace.config, timeout=0.2)}
                if served >= set(self.instances):
                    return
            except ikd.IkdError:
                pass
            time.sleep(0.02)
        pytest.fail(f"ikd serve not ready within {START_TIMEOUT} s: {self.log_text()}")

    def log_text(self) -> str:
        return self.log.read_text(errors="replace")[-2000:]

    def stop(self, sig: int = signal.SIGKILL) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        self.process = None

    def client(self, instance: str = "tr400", **options) -> ikd.Client:
        options.setdefault("timeout", 2.0)
        return ikd.Client(instance, config=self.namespace.config, **options)


@pytest.fixture(scope="session", autouse=True)
def ikd_binary() -> Path:
    if not IKD.is_file():
        pytest.exit(f"{IKD} is missing: build it with `cargo build -p ikd-cli`", returncode=2)
    return IKD


@pytest.fixture(scope="module")
def namespace():
    ns = Namespace()
    yield ns
    ns.remove()


@pytest.fixture(scope="module")
def server(namespace):
    """A server shared by a module's tests (they must not stop it)."""
    srv = Server(namespace, INSTANCES).start()
    yield srv
    srv.stop()


@pytest.fixture
def own_server():
    """A server in a namespace of its own, for tests that kill or restart it."""
    ns = Namespace()
    srv = Server(ns, {"tr400": "tr400"})
    yield srv
    srv.stop()
    ns.remove()


def fk_json(profile: str, q: Sequence[float]) -> dict:
    """``ikd fk --json``: the tip pose at ``q``, computed in-process (``position``, and
    ``rotation`` as three rows)."""
    args = [str(IKD), "--json", "fk", profile, "--q", ",".join(repr(float(x)) for x in q)]
    done = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def solve_json(profile: str, q: Sequence[float], dx: Sequence[float], *flags: str) -> dict:
    """``ikd solve --json``: the same step computed in-process, the reference."""

    def floats(v: Sequence[float]) -> str:
        return ",".join(repr(float(x)) for x in v)  # repr round-trips every f64 exactly

    args = [str(IKD), "--json", "solve", profile, "--q", floats(q), "--dx", floats(dx), *flags]
    done = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def as_list(values) -> list[float]:
    return [float(v) for v in values]
