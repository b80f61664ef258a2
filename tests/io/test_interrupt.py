"""A stop signal that arrives while a file is being written stops the run once it is written.

Raised where it landed, inside h5py, the KeyboardInterrupt of a SIGTERM was swallowed (the run
went on) or left HDF5 broken for the checkpoint written on the way out (SIGSEGV).
"""

import os
import signal

import pytest

import granulargas as gg
from granulargas.errors import Interrupted
from granulargas.io import checkpoint as ckpt_module
from granulargas.io.checkpoint import load_checkpoint


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_signal_during_a_checkpoint_write_stops_the_run_after_it(tmp_path, monkeypatch, signum):
    original = ckpt_module._write_group
    sent = []

    def write_and_signal(group, state, where):
        if not sent and where == "state":  # in the middle of the first checkpoint's HDF5 writes
            sent.append(signum)
            os.kill(os.getpid(), signum)
        return original(group, state, where)

    monkeypatch.setattr(ckpt_module, "_write_group", write_and_signal)
    path = tmp_path / "run.ckpt"
    with pytest.raises(Interrupted) as info:
        gg.simulate(n=80, phi=0.1, collisions=10**7, seed=1, checkpoint=path, checkpoint_every=0.0)
    assert sent == [signum]
    assert info.value.signum == signum and info.value.checkpoint is not None
    state = load_checkpoint(path)  # complete, and the one written on the way out
    assert state["driver"]["phase"] in ("warmup", "sampling")
    assert not list(tmp_path.glob(".*.tmp"))


def test_sigterm_while_checkpointing_all_the_time_always_stops_the_run(tmp_path):
    """`run` writing a checkpoint after every kernel call, SIGTERM at varied instants.

    Before signals were noted and acted on between kernel calls, about one try in five of this
    loop ran on after its SIGTERM (swallowed inside h5py).
    """
    import subprocess
    import sys
    import time

    args = [
        "run",
        "--geometry",
        "circle",
        "--heating",
        "boundary",
        "--n",
        "200",
        "--phi",
        "0.05",
        "--eta",
        "0.8",
        "--collisions-per-disk",
        "8000",
        "--seed",
        "4",
        "--checkpoint-every",
        "0.0001",
        "--no-progress",
    ]
    for k in range(5):
        path = tmp_path / f"run{k}.ckpt"
        proc = subprocess.Popen(
            [sys.executable, "-m", "granulargas", *args, "--checkpoint", str(path)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        try:
            deadline = time.monotonic() + 60
            while not path.exists() and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(0.03 * k)
            proc.send_signal(signal.SIGTERM)
            _, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert b"checkpoint saved" in err
        load_checkpoint(path)
