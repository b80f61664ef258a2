"""Where ``stop_on_signals`` raises its ``Interrupted``: only in this package's own code.

A signal that arrives while the main thread runs fragile code (Numba, h5py, an import, a
garbage collector's weak-reference callback) or writes a file is held and sent to the main
thread again until it is back in granulargas. The code that stands in for "this package's
code" below is compiled under a file name inside the package: that file name is all the check
looks at.
"""

import os
import signal
import subprocess
import sys
import threading
import time
import weakref
from pathlib import Path

import pytest

import granulargas
from granulargas.errors import Interrupted
from granulargas.sweep.runner import interruptible, stop_on_signals
from tests.sweep.helpers import subprocess_env

PACKAGE = Path(granulargas.__file__).parent


def _in_package(source: str, name: str = "_stand_in.py") -> dict:
    """Run ``source`` as if it were a module of the package; return its namespace."""
    space: dict = {"sys": sys, "time": time}
    exec(compile(source, str(PACKAGE / name), "exec"), space)
    return space


def test_the_package_own_frames_are_interruptible_and_others_are_not():
    ours = _in_package("def frame():\n    return sys._getframe()\n")["frame"]
    assert interruptible(ours())
    assert not interruptible(sys._getframe())  # a test file: not this package
    assert not interruptible(None)


def test_a_package_frame_below_fragile_code_is_not_interruptible():
    """Our code called back from h5py (or Numba's compiler) must not raise into it."""
    ours = _in_package("def frame():\n    return sys._getframe()\n")["frame"]
    import h5py

    fragile = os.path.join(os.path.dirname(h5py.__file__), "_hl", "_stand_in.py")
    caller = {"ours": ours}
    exec(compile("def call():\n    return ours()\n", fragile, "exec"), caller)
    assert not interruptible(caller["call"]())


def test_package_code_run_by_a_weakref_callback_is_not_interruptible():
    """The garbage collector runs callbacks anywhere; an exception there would be dropped."""
    ours = _in_package("def frame():\n    return sys._getframe()\n")["frame"]

    class Thing:
        pass

    frames = []
    thing = Thing()
    weakref.finalize(thing, lambda: frames.append(ours()))
    del thing
    assert len(frames) == 1 and not interruptible(frames[0])


def test_a_signal_in_foreign_code_waits_for_the_package_code():
    """Raised neither in the test's frame nor later in it, but in the package's loop."""
    loop = _in_package(
        "def spin(log):\n"
        "    log.append('spinning')\n"
        "    end = time.monotonic() + 10.0\n"
        "    while time.monotonic() < end:\n"
        "        pass\n"
        "    log.append('not interrupted')\n"
    )["spin"]
    log: list[str] = []
    t0 = time.monotonic()
    with pytest.raises(Interrupted) as caught:
        with stop_on_signals():
            signal.raise_signal(signal.SIGTERM)  # lands here, in the test: held
            log.append("went on")
            loop(log)
    assert caught.value.signum == signal.SIGTERM
    assert log == ["went on", "spinning"]
    assert time.monotonic() - t0 < 5.0  # the first retries come after 10, 20, 40 ms
    assert not [t for t in threading.enumerate() if isinstance(t, threading.Timer)]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler before the block


def test_a_signal_still_held_when_the_block_ends_is_raised_on_its_way_out():
    done = []
    with pytest.raises(Interrupted) as caught:
        with stop_on_signals():
            signal.raise_signal(signal.SIGHUP)
            done.append(True)
    assert done == [True] and caught.value.signum == signal.SIGHUP
    assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL


def test_a_second_signal_while_the_first_is_held_stops_the_process_at_once():
    script = (
        "import signal, time\n"
        "from granulargas.sweep.runner import stop_on_signals\n"
        "with stop_on_signals():\n"
        "    signal.raise_signal(signal.SIGINT)\n"  # held: this is not the package's code
        "    print('held', flush=True)\n"
        "    signal.raise_signal(signal.SIGINT)\n"
        "    print('survived', flush=True)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script],
        env=subprocess_env(),
        capture_output=True,
        timeout=60,
    )
    assert proc.stdout.decode().split() == ["held"]
    assert proc.returncode == -signal.SIGINT


SPIN = (
    "def spin(log, seconds=10.0):\n"
    "    log.append('spinning')\n"
    "    end = time.monotonic() + seconds\n"
    "    while time.monotonic() < end:\n"
    "        pass\n"
    "    log.append('not interrupted')\n"
)


def test_a_signal_while_a_file_is_written_waits_for_the_file_even_with_other_threads():
    """kill PID goes to any thread that does not block it; the handler still runs in the main
    thread, which must not raise while it writes (``signals_deferred``)."""
    from granulargas.io.atomic import signals_deferred

    spin = _in_package(SPIN)["spin"]
    other = threading.Event()
    helper = threading.Thread(target=other.wait, daemon=True)  # a thread that takes signals
    helper.start()
    log: list[str] = []
    try:
        with pytest.raises(Interrupted) as caught:
            with stop_on_signals():
                with signals_deferred():
                    os.kill(os.getpid(), signal.SIGTERM)
                    spin(log, 0.3)  # the package's code, but writing a file: held
                    log.append("written")
                spin(log)
    finally:
        other.set()
    assert caught.value.signum == signal.SIGTERM
    assert log == ["spinning", "not interrupted", "written", "spinning"]


def test_a_block_entered_by_an_import_is_still_interrupted_in_the_package(tmp_path):
    """Frames above the block (here importlib's, which are fragile) do not count."""
    module = tmp_path / "gg_started_on_import.py"
    module.write_text(
        "import signal\n"
        "from granulargas.sweep.runner import stop_on_signals\n"
        "LOG = []\n"
        "def run(spin):\n"
        "    with stop_on_signals():\n"
        "        signal.raise_signal(signal.SIGINT)\n"
        "        spin(LOG)\n"
    )
    spin = _in_package(SPIN)["spin"]
    sys.path.insert(0, str(tmp_path))
    try:
        import gg_started_on_import as mod
    finally:
        sys.path.remove(str(tmp_path))
    t0 = time.monotonic()
    with pytest.raises(Interrupted):
        mod.run(spin)
    assert mod.LOG == ["spinning"] and time.monotonic() - t0 < 5.0


def test_an_interrupt_dropped_by_a_finalizer_is_held_again():
    """Raised inside a generator's finalizer (package code), the exception is only printed:
    the signal must then be raised again at the next safe point."""
    space = _in_package(
        "import signal\n"
        "def gen():\n"
        "    try:\n"
        "        yield 1\n"
        "    finally:\n"
        "        signal.raise_signal(signal.SIGHUP)\n"
        "        x = 1\n"
        "        x += 1\n",
        name="_stand_in_gen.py",
    )
    spin = _in_package(SPIN)["spin"]
    log: list[str] = []
    with pytest.raises(Interrupted) as caught:
        with stop_on_signals():
            g = space["gen"]()
            next(g)
            del g  # the finalizer runs here and drops what it raised
            log.append("after the finalizer")
            spin(log)
    assert caught.value.signum == signal.SIGHUP
    assert log == ["after the finalizer", "spinning"]


def test_a_signal_held_when_the_block_fails_is_raised_instead_of_the_error():
    with pytest.raises(Interrupted) as caught:
        with stop_on_signals():
            signal.raise_signal(signal.SIGINT)  # held: this frame is not the package's
            raise RuntimeError("a task failed")
    assert caught.value.signum == signal.SIGINT
    assert isinstance(caught.value.__cause__, RuntimeError)


def test_a_signal_held_when_the_block_exits_by_sys_exit_is_raised_instead():
    with pytest.raises(Interrupted) as caught:
        with stop_on_signals():
            signal.raise_signal(signal.SIGTERM)
            sys.exit(0)
    assert caught.value.signum == signal.SIGTERM


def test_a_nested_block_takes_the_stop_held_by_the_outer_one():
    spin = _in_package(SPIN)["spin"]
    log: list[str] = []
    t0 = time.monotonic()
    with pytest.raises(Interrupted) as caught:
        with stop_on_signals():
            signal.raise_signal(signal.SIGINT)  # held by the outer block
            with stop_on_signals():
                spin(log)
            log.append("inner block ended")
    assert caught.value.signum == signal.SIGINT
    assert log == ["spinning"] and time.monotonic() - t0 < 5.0


def test_a_backend_stopped_while_it_closes_is_stopped_as_after_an_interrupt(tmp_path):
    """A LocalCluster's close cut off half-way left its workers running."""
    from granulargas.sweep.runner import close_backend
    from granulargas.sweep.store import SweepDir

    calls = []

    class Backend:
        name = "local (2 workers)"
        cluster = None

        def close(self):
            calls.append("close")
            raise Interrupted(signal.SIGTERM)

        def cancel(self):
            calls.append("cancel")

    with pytest.raises(Interrupted):
        close_backend(SweepDir(tmp_path), Backend())
    assert calls == ["close", "cancel"]
