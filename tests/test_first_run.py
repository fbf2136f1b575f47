"""The first run of a back end in a process says that it compiles (not 20 s of silence)."""

from __future__ import annotations

import importlib
import threading
import time

S = importlib.import_module("geardyn.integrate.simulate")  # the module, not the function


def test_a_slow_first_call_says_it_compiles_and_a_quick_one_says_nothing(capsys, monkeypatch):
    monkeypatch.setattr(S, "NOTICE_AFTER_S", 0.05)
    monkeypatch.setattr(S, "_WARM", set())
    with S.compile_notice("demo"):
        time.sleep(0.3)  # a compile
    err = capsys.readouterr().err
    assert "compiling the demo kernels (first run only" in err
    assert "demo kernels ready after" in err
    with S.compile_notice("demo"):  # the second call of the process: silent
        time.sleep(0.1)
    with S.compile_notice("cached"):  # a first call that loads from the cache: silent
        pass
    assert capsys.readouterr().err == ""


def test_threads_starting_together_show_one_notice(capsys, monkeypatch):
    """The first calls of a sweep's worker threads compile together: one notice, not two."""
    monkeypatch.setattr(S, "NOTICE_AFTER_S", 0.05)
    monkeypatch.setattr(S, "_WARM", set())
    go = threading.Barrier(3)

    def first_call():
        go.wait()
        with S.compile_notice("demo"):
            time.sleep(0.3)

    threads = [threading.Thread(target=first_call) for _ in range(3)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    err = capsys.readouterr().err
    assert err.count("compiling the demo kernels") == 1 and err.count("ready after") == 1
