"""Every command module ends the same way: its status, or Ctrl-C as one line and 130."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from experiments.app.entry import INTERRUPTED, TERMINATED, ConfigError, command

ROOT = Path(__file__).resolve().parents[2]


def _start(script: str, *args: str, **kwargs: Any) -> subprocess.Popen[str]:
    """``python -c script args…`` from the checkout, its output piped as text."""
    return subprocess.Popen(
        [sys.executable, "-c", script, *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


@pytest.mark.parametrize(("ret", "status"), [(None, 0), (0, 0), (2, 2), ("a table", 0)])
def test_command_exits_with_mains_status(ret: object, status: int) -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as e:
        command(lambda: ret)
    assert e.value.code == status
    assert signal.getsignal(signal.SIGTERM) is before  # its SIGTERM handler is put back


def test_command_turns_ctrl_c_into_one_line_and_130(capsys: pytest.CaptureFixture[str]) -> None:
    def main() -> None:
        raise KeyboardInterrupt

    with pytest.raises(SystemExit) as e:
        command(main)
    assert e.value.code == 130
    assert capsys.readouterr().err == INTERRUPTED + "\n"


def test_sigterm_unwinds_the_command_so_its_temporary_folder_goes(tmp_path: Path) -> None:
    """SIGTERM (a cluster's or a supervisor's stop) ends a command as Ctrl-C does: the
    ``with`` blocks clean up (the regression's shared run folder), one line, status 143."""
    script = (
        "import sys, tempfile, time\n"
        "from experiments.app.entry import command\n"
        "def main():\n"
        "    with tempfile.TemporaryDirectory(dir=sys.argv[1]) as d:\n"
        "        print(d, flush=True)\n"
        "        time.sleep(60)\n"
        "command(main)\n"
    )
    proc = _start(script, str(tmp_path))
    assert proc.stdout is not None
    folder = Path(proc.stdout.readline().strip())
    assert folder.is_dir()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM
    assert err.strip() == TERMINATED
    assert not folder.exists()


def test_every_command_module_ends_through_command() -> None:
    """A module run with ``python -m`` that handles its own end would print a traceback
    on Ctrl-C (check_results and the studies once did)."""
    for path in sorted((ROOT / "experiments").rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        m = re.search(r'\nif __name__ == "__main__":\n(.*)\Z', text, re.S)
        if m is None:
            continue
        body = m.group(1)
        if path.name == "run.py":  # the Hydra app: its own handler (run.py, also 130)
            continue
        assert "command(main)" in body, path.relative_to(ROOT)


@pytest.mark.slow
def test_ctrl_c_in_a_study_is_one_line(tmp_path: Path) -> None:
    """The tuning map runs a process pool: Ctrl-C gives one line, no worker traceback."""
    p = _start(
        _MAP,
        str(tmp_path),
        # a shell without job control (make test in the background, CI) starts commands
        # with SIGINT ignored and the child inherits it: restore the default
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # the child says when its imports are done (a fixed sleep alone raced the imports on
    # a loaded machine); its first progress line says the pool's workers are running tasks
    assert p.stdout is not None and p.stdout.readline().strip() == "ready"
    assert p.stderr is not None
    first = p.stderr.readline()
    assert first.startswith("tuning map: "), first
    assert p.poll() is None, "the study ended before Ctrl-C"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)  # the pool is terminated, not waited for
    assert p.returncode == 130
    err = first + err
    assert "Traceback" not in err, err
    *progress, last = err.strip().splitlines()
    assert last == INTERRUPTED  # after the progress lines, the one line of the end
    assert all(line.startswith("tuning map: ") for line in progress), progress
    assert not list(tmp_path.iterdir())  # nothing written, not even half


_MAP = """
import sys
from pathlib import Path
from experiments.studies import tuning_map
from experiments.app.entry import command
out = Path(sys.argv[1])
print("ready", flush=True)
command(lambda: tuning_map.main(results=out, figures=out))
"""


def _pool_in_a_pool(pid_file: str) -> None:
    """A pool worker that runs a pool of its own and waits on it (as a regression product)."""
    import os

    from experiments.app.entry import worker_pool

    with worker_pool(1) as inner:
        pid = inner.submit(os.getpid).result()
        busy = inner.submit(time.sleep, 60)
        Path(pid_file).write_text(str(pid))
        busy.result()


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except FileNotFoundError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_ending_a_pool_ends_the_pools_its_workers_run(tmp_path: Path) -> None:
    """An interrupt ends the workers and their own workers: none runs on as an orphan."""
    from experiments.app.entry import worker_pool

    pid_file = tmp_path / "pid"
    with pytest.raises(KeyboardInterrupt), worker_pool(1) as outer:
        outer.submit(_pool_in_a_pool, str(pid_file))
        deadline = time.monotonic() + 60
        while not pid_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        inner_pid = int(pid_file.read_text())
        assert _alive(inner_pid)
        raise KeyboardInterrupt
    deadline = time.monotonic() + 10
    while _alive(inner_pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    orphan = _alive(inner_pid)
    if orphan:  # end it here, or this test process waits on it at exit
        import os

        os.kill(inner_pid, signal.SIGKILL)
    assert not orphan, "the inner pool's worker outlived the interrupt"


def test_a_bad_option_of_a_command_is_one_line_and_status_2(capsys) -> None:
    """The studies', claims' and checks' CLIs raise ConfigError for a bad option (issue 27):
    one line naming the option as typed, status 2, like a bad results file."""

    def main() -> None:
        raise ConfigError("--seeds: must be >= 1, got 0")

    with pytest.raises(SystemExit) as stop:
        command(main)
    assert stop.value.code == 2
    assert capsys.readouterr().err == "error: --seeds: must be >= 1, got 0\n"
