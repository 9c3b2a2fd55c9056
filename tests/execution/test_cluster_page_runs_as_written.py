"""docs/cluster.md runs as written: its scheduler, its workers and its check sweep.

The page's shell blocks are run by ``sh`` with only the placeholders filled in:
``SCHEDULER-HOST`` (127.0.0.1), the ports 8786 and 8787 (free ones, so runs
side by side do not collide) and ``/path/to/mfcr-shape`` (a checkout made of
links to this one, with ``.venv`` linked to the environment running the tests,
so the page's relative ``.venv/bin/...`` and ``out/...`` land in a scratch
folder). ``PYTHONPATH`` is taken out of the environment: the page's own lines
must make the project importable. Two worker machines of one core each are
played by running the worker block twice, each pinned to one core (so its
``$(nproc)`` is 1). Whatever fails, every process the page started is stopped.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import ROOT

if importlib.util.find_spec("distributed") is None:  # found, not imported: only the tests using it load it
    pytest.skip("could not import 'distributed'", allow_module_level=True)

PAGE = ROOT / "docs" / "cluster.md"
START_TIMEOUT_S = 60.0


def shell_blocks(text: str) -> list[str]:
    """The page's ```sh blocks, in order."""
    return re.findall(r"^```sh\n(.*?)^```$", text, flags=re.S | re.M)


def block(blocks: list[str], first_line: str) -> str:
    """The one block whose first line starts with ``first_line`` (a comment naming the machine)."""
    found = [b for b in blocks if b.startswith(first_line)]
    assert len(found) == 1, f"docs/cluster.md: expected one block starting {first_line!r}, found {len(found)}"
    return found[0]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def fill(text: str, fills: dict[str, str]) -> str:
    for placeholder, value in fills.items():
        text = text.replace(placeholder, value)
    return text


def make_checkout(where: Path) -> Path:
    """A project folder of links to this checkout's files, with ``.venv`` the running environment."""
    where.mkdir()
    for entry in ROOT.iterdir():
        if entry.name not in {".venv", "out", ".git"}:
            (where / entry.name).symlink_to(entry)
    (where / ".venv").symlink_to(sys.prefix)
    return where


def stop(proc: subprocess.Popen[bytes]) -> None:
    """Stop the process group ``proc`` leads (sh, the dask command, its nanny and worker processes)."""
    for sig, wait_s in ((signal.SIGTERM, 15.0), (signal.SIGKILL, 10.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            proc.poll()  # reap sh, so that only live members keep the group
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.1)
    proc.wait(timeout=5)


class Page:
    """Runs the page's blocks as background processes and stops them all at the end."""

    def __init__(self, env: dict[str, str], logs: Path) -> None:
        self.env = env
        self.logs = logs
        self.procs: list[subprocess.Popen[bytes]] = []

    def start(self, name: str, script: str, cpu: int | None = None) -> None:
        def pin() -> None:
            if cpu is not None:
                os.sched_setaffinity(0, {cpu})

        log = (self.logs / f"{name}.log").open("wb")
        self.procs.append(
            subprocess.Popen(
                ["sh", "-e", "-c", script],
                cwd=self.logs,
                env=self.env,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,  # one process group per block: stopped as a whole
                preexec_fn=pin,
            )
        )
        log.close()

    def log_tails(self) -> str:
        logs = sorted(self.logs.glob("*.log"))
        return "\n".join(f"--- {p.name}\n{p.read_text(errors='replace')[-1500:]}" for p in logs)

    def stop_all(self) -> None:
        for proc in self.procs:
            stop(proc)


@pytest.fixture
def page(tmp_path: Path) -> Iterator[Page]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    logs = tmp_path / "logs"
    logs.mkdir()
    runner = Page(env, logs)
    try:
        yield runner
    finally:
        runner.stop_all()
    for proc in runner.procs:
        assert proc.poll() is not None


def wait_for_workers(address: str, count: int, page: Page) -> list[dict[str, object]]:
    """The scheduler's workers once ``count`` have joined (fails with the logs after START_TIMEOUT_S)."""
    import distributed

    deadline = time.monotonic() + START_TIMEOUT_S
    while True:
        try:
            with distributed.Client(address, timeout=5) as client:
                while time.monotonic() < deadline:
                    workers = list(client.scheduler_info(n_workers=-1)["workers"].values())
                    if len(workers) >= count:
                        return workers
                    time.sleep(0.2)
        except OSError:
            pass  # not listening yet
        if time.monotonic() >= deadline:
            pytest.fail(f"no {count} workers within {START_TIMEOUT_S:g} s\n{page.log_tails()}")
        time.sleep(0.2)


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="pins each worker to one core (Linux)")
def test_the_cluster_page_runs_as_written(tmp_path: Path, page: Page) -> None:
    blocks = shell_blocks(PAGE.read_text())
    scheduler = block(blocks, "# on the scheduler machine")
    worker = block(blocks, "# on each worker machine")
    check = block(blocks, "# from any machine that can reach the scheduler")
    # The check compares the cluster's files with a sweep on this machine: that one must not use it.
    assert check.count("--scheduler") == 1

    checkout = make_checkout(tmp_path / "mfcr-shape")
    port = free_port()
    fills = {
        "SCHEDULER-HOST": "127.0.0.1",
        "/path/to/mfcr-shape": str(checkout),
        "8786": str(port),
        "8787": str(free_port()),
    }
    cpus = sorted(os.sched_getaffinity(0))
    page.start("scheduler", fill(scheduler, fills))
    for k in range(2):
        page.start(f"worker-{k}", fill(worker, fills), cpu=cpus[k % len(cpus)])
    workers = wait_for_workers(f"tcp://127.0.0.1:{port}", 2, page)
    assert [w["nthreads"] for w in workers] == [1, 1]  # one process per core, one thread each

    done = subprocess.run(
        ["sh", "-e", "-c", fill(check, fills)],
        cwd=tmp_path,
        env=page.env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, f"{done.stdout}\n{done.stderr}\n{page.log_tails()}"
    assert done.stdout.endswith("the cluster gives the same files\n")

    remote, here = checkout / "out" / "cluster-check", checkout / "out" / "cluster-check-here"
    names = {"results.csv", "shapes.csv", "sweep.json", "overlay.png", "summary.png", ".mfcr-outputs.json"}
    assert {p.name for p in remote.iterdir()} == names
    assert {p.name for p in here.iterdir()} == names
    for name in sorted(names):
        assert (remote / name).read_bytes() == (here / name).read_bytes(), name
    rows = (remote / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 16  # a header and one row per variant of the 4 x 2 x 2 grid


def command_lines(script: str) -> list[str]:
    """The commands of a shell block: continuation lines joined, comments and blank lines dropped."""
    joined = script.replace("\\\n", " ")
    lines = (line.strip() for line in joined.splitlines())
    return [line for line in lines if line and not line.startswith("#")]


def test_every_main_py_line_on_the_page_parses() -> None:
    # The blocks the slow test cannot run (the 10,000-variant sweep, the fit on SLURM) still
    # must name options the commands have: a renamed flag fails here, not on a user's cluster.
    from mfcr_cli import build_parser

    blocks = shell_blocks(PAGE.read_text())
    lines = [line for b in blocks for line in command_lines(b) if " main.py " in f" {line} "]
    assert len(lines) >= 4  # the check sweep's two runs, the real sweep, the fit
    for line in lines:
        argv = shlex.split(line)
        argv = argv[argv.index("main.py") + 1 :]
        with contextlib.redirect_stderr(io.StringIO()) as err:
            try:
                build_parser(only=argv[0]).parse_args(argv)
            except SystemExit:
                pytest.fail(f"docs/cluster.md: {line}\n{err.getvalue()}")


def test_every_scheduler_the_page_starts_can_import_the_project() -> None:
    # The scheduler unpickles the tasks: its process needs the project as much as the workers do.
    # The slow test runs the hand-started one; the batch-system script hosts one in its own process.
    starts = [
        line
        for b in shell_blocks(PAGE.read_text())
        for line in command_lines(b)
        if "dask scheduler" in line or "start_cluster.py" in line
    ]
    assert len(starts) == 2
    for line in starts:
        assert line.startswith("PYTHONPATH=$PWD "), line
    (script,) = re.findall(r"^```python\n(.*?)^```$", PAGE.read_text(), flags=re.S | re.M)
    compile(script, "start_cluster.py", "exec")
    assert '"export PYTHONPATH=$PWD"' in script  # and its workers, in the jobs' prologue
