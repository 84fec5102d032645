"""bie_mpi.results.writer (issue 17, "No silent wrong results"): an output path is claimed by one live run
at a time (`path.lock` with the PID; another live run's claim refused in one line, a dead one's taken
over), and a full disk is one OutputError line with nothing under the final name (the file is built in
memory and written by plain I/O), on a monkeypatched `open` and on a real 64 kB tmpfs."""
import errno
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

from bie_mpi.results import writer
from tmpfs_util import tiny_tmpfs

# ~256 kB of data: more than the tiny tmpfs holds.
BIG = {"g": ({"d": np.arange(32768.0)}, {"k": 1})}
SMALL = {"g": ({"d": [1.0, 2.0]}, {})}


def _dead_pid():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


@pytest.fixture
def live_pid():
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    yield proc.pid
    proc.kill()
    proc.wait()


def test_claim_writes_our_pid_and_release_removes_it(tmp_path):
    path = str(tmp_path / "r.h5")
    assert writer.claim(path) is None
    assert (tmp_path / "r.h5.lock").read_text() == str(os.getpid())
    assert writer.claim(path) is None            # our own claim again: fine
    writer.release(path)
    assert not (tmp_path / "r.h5.lock").exists()
    writer.release(path)                         # nothing to release: no error


def test_a_live_run_holding_the_path_is_refused_in_one_line(tmp_path, live_pid):
    path = str(tmp_path / "r.h5")
    (tmp_path / "r.h5.lock").write_text(str(live_pid))
    msg = writer.claim(path)
    assert msg == (f"output.path = {path!r}: another run (PID {live_pid}) is writing it; wait for it or "
                   f"choose another path")
    writer.release(path)                         # not ours: kept
    assert (tmp_path / "r.h5.lock").read_text() == str(live_pid)


@pytest.mark.parametrize("content", ["dead", "", "garbage\n", "0", "-1"])
def test_a_dead_or_unreadable_claim_is_taken_over(tmp_path, content):
    path = str(tmp_path / "r.h5")
    (tmp_path / "r.h5.lock").write_text(str(_dead_pid()) if content == "dead" else content)
    assert writer.claim(path) is None
    assert (tmp_path / "r.h5.lock").read_text() == str(os.getpid())
    writer.release(path)


def test_claim_where_no_lock_can_be_made_is_one_line(tmp_path):
    msg = writer.claim(str(tmp_path / "nowhere" / "r.h5"))
    assert msg.startswith(f"output.path = {str(tmp_path / 'nowhere' / 'r.h5')!r}: cannot create ") and "\n" not in msg


def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


class _FullFile:
    """A file whose writes fail like a full disk's (after open succeeded)."""

    def __init__(self, path, mode):
        self.inner = open(path, mode)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.inner.close()

    def write(self, data):
        _enospc()

    def flush(self):
        pass

    def fileno(self):
        return self.inner.fileno()


@pytest.mark.parametrize("how", ["open", "write"])
def test_full_disk_is_one_output_error_and_keeps_the_old_file(tmp_path, monkeypatch, how):
    path = tmp_path / "r.h5"
    path.write_bytes(b"an earlier result")
    monkeypatch.setattr(writer, "open", _enospc if how == "open" else _FullFile, raising=False)
    with pytest.raises(writer.OutputError) as info:
        writer.write(str(path), {"x": 1}, SMALL)
    assert str(info.value) == (f"output {str(path)!r}: cannot be written (No space left on device); "
                               f"no output written")
    assert path.read_bytes() == b"an earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5"]


def test_full_tmpfs(tmp_path):
    """A real full disk: a 64 kB tmpfs and a ~260 kB result. One OutputError line, no file, no temporary;
    the space is back afterwards (a small result then fits)."""
    with tiny_tmpfs(tmp_path / "disk") as disk:
        path = os.path.join(disk, "r.h5")
        with pytest.raises(writer.OutputError) as info:
            writer.write(path, {"x": 1}, BIG)
        assert str(info.value) == f"output {path!r}: cannot be written (No space left on device); no output written"
        assert os.listdir(disk) == []
        writer.write(path, {"x": 1}, SMALL)
        with h5py.File(path, "r") as f:
            assert list(f["g/d"][()]) == [1.0, 2.0]
        assert os.listdir(disk) == ["r.h5"]
