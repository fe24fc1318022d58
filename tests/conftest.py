import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
# The tests are of this checkout's code, whatever foilopt is installed: an editable install of
# another clone would be imported instead (a newcomer's clone passed main's tests). So in this
# process and in every process it starts (the CLI's, the notebooks' kernels).
sys.path.insert(0, str(SRC))
os.environ["PYTHONPATH"] = os.pathsep.join([str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])])

import foilopt  # noqa: E402

if Path(foilopt.__file__).resolve().parent != SRC / "foilopt":
    pytest.exit(f"foilopt is imported from {foilopt.__file__}, not from this checkout's {SRC}", returncode=4)
os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_addoption(parser):
    parser.addoption("--slow", action="store_true", help="also run the tests marked slow (CI runs them all)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --slow (CI does)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def paper() -> foilopt.Problem:
    """MODEL.md section 6 case: the defaults."""
    return foilopt.Problem()


@pytest.fixture
def sigkills(monkeypatch) -> list[int]:
    """The pids foilopt SIGKILLs (a worker that did not stop on SIGTERM within the grace): a test
    that a stop is taken at once asserts this stays empty, where a time bound would be a race."""
    import multiprocessing.process

    killed: list[int] = []
    kill = multiprocessing.process.BaseProcess.kill

    def recorded(self):
        killed.append(self.pid)
        kill(self)

    monkeypatch.setattr(multiprocessing.process.BaseProcess, "kill", recorded)
    return killed


def kill_once(worker, killed: list[int]):
    """An ``on_point`` callback that kills a background worker's process at its first call (its pid
    into ``killed``)."""

    def kill(row):
        if not killed:
            killed.extend(p.pid for p in worker._pool._processes.values())
            for pid in killed:
                os.kill(pid, signal.SIGKILL)

    return kill


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run the ``foilopt`` command line as a user would, capturing output: in this process
    (``foilopt.cli.main``, what the console script calls), which spares each test the ~1 s a new
    Python spends importing CasADi, SciPy and pandas. :func:`run_cli_process` starts a real one."""
    import contextlib
    import io

    from foilopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    old = Path.cwd()
    os.chdir(cwd or ROOT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as exc:  # argparse: --help, --version, usage errors
                code = exc.code if isinstance(exc.code, int) else 2
    finally:
        os.chdir(old)
    return subprocess.CompletedProcess(["foilopt", *args], code, out.getvalue(), err.getvalue())


def run_cli_process(*args: str, cwd: Path | None = None, timeout: float = 900, **kwargs) -> subprocess.CompletedProcess:
    """Run ``python -m foilopt.cli`` in a new process (signals, umask, worker processes). The
    timeout catches a hang, not a slow machine."""
    return subprocess.run(
        [sys.executable, "-m", "foilopt.cli", *args], capture_output=True, text=True, cwd=cwd or ROOT,
        timeout=timeout, **kwargs,
    )  # fmt: skip


@pytest.fixture(scope="session")
def regenerated(tmp_path_factory) -> Path:
    """A fresh ``foilopt regenerate`` of every shipped problem, once per test session."""
    out = tmp_path_factory.mktemp("results")
    # About 10 min on 2 idle cores, 22 min on a loaded machine, longer beside the other tests: the
    # timeout is for a hang.
    proc = run_cli_process(
        "regenerate",
        "--problems",
        str(ROOT / "problems"),
        "--out",
        str(out),
        "--quiet",
        "--jobs",
        "2",
        timeout=3600,
    )
    # 1: some shipped result is not optimal (unconfirmed by the panel method, unconverged): said in its files
    assert proc.returncode in (0, 1), proc.stderr
    return out
