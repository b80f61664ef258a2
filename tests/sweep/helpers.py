"""Helpers of the sweep tests: tiny sweeps, child-process environment, result comparison."""

import os
from pathlib import Path

import numpy as np

import granulargas

SRC = Path(granulargas.__file__).resolve().parents[1]
#: Scalars that measure the machine, not the physics: they differ from run to run.
TIMING_SCALARS = {"kernel_time_s", "collisions_per_s", "wall_time_s", "compile_time_s"}


def small_spec(**changes) -> dict:
    """8 runs of 20-30 uniformly heated disks, 300 sampled collisions each (~0.03 s a run)."""
    spec = {
        "sweep": {"seeds": 2, "root_seed": 11},
        "fixed": {
            "geometry": "periodic",
            "heating": "uniform",
            "dt": 0.5,
            "eta": 0.8,
            "collisions": 300,
        },
        "grid": {"n": [20, 30], "phi": [0.04, 0.08]},
    }
    for table, values in changes.items():
        if isinstance(values, dict) and isinstance(spec.get(table), dict):
            spec[table] = {**spec[table], **values}
        else:
            spec[table] = values
    return spec


def write_toml(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def subprocess_env() -> dict:
    """Environment for child processes: this checkout importable, one Numba thread."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), *filter(None, [env.get("PYTHONPATH")])])
    env["NUMBA_NUM_THREADS"] = "1"
    return env


def physics(path: Path) -> dict:
    """Everything in a result file that the physics determines (timings and meta left out)."""
    r = granulargas.load(path)
    out = {
        "kind": r.kind,
        "params": r.params,
        "scalars": {k: v for k, v in r.scalars.items() if k not in TIMING_SCALARS},
    }
    h = r.histogram
    out["histogram"] = (
        None
        if h is None
        else {
            "counts": h.counts,
            "moments": h.moments,
            "lo": h.lo,
            "width": h.width,
            "frames": h.frames,
        }
    )
    for group in ("series", "profiles", "state", "snapshots"):
        out[group] = getattr(r, group)
    return out


def assert_same(a, b, where=""):
    """Bit-for-bit equality of nested dicts of arrays and scalars (NaN equal to NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {set(a) ^ set(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype == b.dtype, where
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    elif isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def assert_same_runs(dir_a: Path, dir_b: Path) -> int:
    """The two sweep directories hold the same result files, identical in physics content."""
    a = sorted(p.name for p in (dir_a / "runs").glob("*.h5"))
    b = sorted(p.name for p in (dir_b / "runs").glob("*.h5"))
    assert a == b and a
    for name in a:
        assert_same(physics(dir_a / "runs" / name), physics(dir_b / "runs" / name), name)
    return len(a)


def summary_rows(sweep_dir: Path) -> list[dict]:
    """summary.csv as dicts, without the columns that measure the machine."""
    import csv

    with open(sweep_dir / "summary.csv", newline="") as f:
        return [
            {k: v for k, v in row.items() if k not in TIMING_SCALARS} for row in csv.DictReader(f)
        ]


# -- commands started as processes and stopped by signals (test_kill) ------------------------
def start_command(args: list[str], **kw):
    """``granulargas ARGS`` as a child process (stderr captured), in its own session."""
    import subprocess
    import sys

    code = "from granulargas.cli.main import main; main()"
    return subprocess.Popen(
        [sys.executable, "-c", code, *args],
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # a Ctrl-C in the terminal running the tests does not reach it
        **kw,
    )


class Descendants:
    """Every process below ``pid`` seen by :meth:`poll`, identified by (pid, start time)."""

    def __init__(self, pid: int):
        import psutil

        self.root = psutil.Process(pid)
        self.seen: dict[int, float] = {}

    def poll(self) -> int:
        import psutil

        try:
            for p in self.root.children(recursive=True):
                try:
                    self.seen.setdefault(p.pid, p.create_time())
                except psutil.Error:
                    pass
        except psutil.Error:
            pass
        return len(self.seen)

    def alive(self) -> list[int]:
        """Those still running (a zombie is not: it runs nothing and holds no file)."""
        import psutil

        out = []
        for pid, created in self.seen.items():
            try:
                p = psutil.Process(pid)
                if p.create_time() == created and p.status() != psutil.STATUS_ZOMBIE:
                    out.append(pid)
            except psutil.Error:
                pass
        return out

    def assert_all_gone(self, timeout: float = 5.0) -> None:
        import time

        end = time.monotonic() + timeout
        while self.alive() and time.monotonic() < end:
            time.sleep(0.05)
        left = self.alive()
        for pid in left:  # do not leave them to the next test
            try:
                os.kill(pid, 9)
            except OSError:
                pass
        assert not left, f"processes still running {timeout} s after their parent: {left}"


def run_until(proc, descendants: Descendants, ready, timeout: float = 60.0) -> None:
    """Poll the child and its descendants until ``ready()``; fail if it ends first."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        descendants.poll()
        if proc.poll() is not None:
            raise AssertionError(
                f"the command ended ({proc.returncode}) before it could be signalled:\n"
                + proc.stderr.read().decode()
            )
        if ready():
            descendants.poll()
            return
        time.sleep(0.02)
    raise AssertionError("timed out waiting for the command to get going")


def finish_after_signal(proc, signum: int, timeout: float = 30.0) -> str:
    """Send ``signum`` to the child alone; wait for it; return its stderr."""
    import signal

    proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=timeout)
    except Exception:
        proc.kill()
        raise
    if signum == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        text = err.decode()
        assert proc.returncode == 128 + signum, text
        lines = text.strip().splitlines()
        assert "Traceback" not in text, text
        # the last line is ours; distributed may warn before it (a dashboard port in use when
        # other clusters run on the machine), which is not the command's output
        assert lines and "again to resume" in lines[-1], text
        assert sum("interrupted" in line for line in lines) == 1, text
    return err.decode()


def file_states(directory: Path) -> dict:
    """name -> (inode, mtime, bytes) of every finished result file in ``directory/runs``."""
    return {
        p.name: (p.stat().st_ino, p.stat().st_mtime_ns, p.read_bytes())
        for p in sorted((directory / "runs").glob("*.h5"))
    }


def assert_untouched(before: dict, directory: Path) -> None:
    after = {p.name: p for p in (directory / "runs").glob("*.h5")}
    for name, (ino, mtime, data) in before.items():
        st = after[name].stat()
        assert (st.st_ino, st.st_mtime_ns) == (ino, mtime), name
        assert after[name].read_bytes() == data, name
