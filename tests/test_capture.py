"""Capturing CasADi's messages is per thread (gaitopt._capture): concurrent captures neither
mix their text nor leave the process's stdout replaced."""

from __future__ import annotations

import sys
import threading

import numpy as np

import gaitopt
from gaitopt._capture import captured


def test_interleaved_captures_keep_their_own_text_and_restore_the_streams():
    stdout, stderr = sys.stdout, sys.stderr
    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()
    texts = {}

    def a():
        with captured() as buf:
            a_in.set()
            b_in.wait(5)
            print("from a")
        texts["a"] = buf.getvalue()
        a_out.set()

    def b():
        a_in.wait(5)
        with captured() as buf:
            b_in.set()
            a_out.wait(5)  # a leaves first: with contextlib.redirect_stdout, b would then restore a's buffer for good
            print("from b")
            print("b's error", file=sys.stderr)
        texts["b"] = buf.getvalue()

    threads = [threading.Thread(target=f) for f in (a, b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    assert texts == {"a": "from a\n", "b": "from b\nb's error\n"}
    assert sys.stdout is stdout and sys.stderr is stderr


def test_other_threads_print_through_while_one_captures(capsys):
    started, done = threading.Event(), threading.Event()

    def quiet():
        with captured() as buf:
            started.set()
            done.wait(5)
            print("hidden")
        assert buf.getvalue() == "hidden\n"

    t = threading.Thread(target=quiet)
    t.start()
    started.wait(5)
    print("shown")
    done.set()
    t.join(10)
    assert capsys.readouterr().out == "shown\n"


def test_nested_captures_go_to_the_innermost():
    with captured() as outer:
        print("1")
        with captured() as inner:
            print("2")
        print("3")
    assert (outer.getvalue(), inner.getvalue()) == ("1\n3\n", "2\n")


def test_verifications_in_two_threads_leave_stdout_alone():
    """Two gaits verified at once (as a threaded sweep would): both results, and stdout is the same object after."""
    sw = gaitopt.models.purcell()
    gaits = [
        gaitopt.simulate_gait(sw, gaitopt.Fourier(mean=[0.0, 0.0], cos=[[a, 0.0]], sin=[[0.0, a]]), 1.0)
        for a in (0.2, 0.3)
    ]
    stdout = sys.stdout
    results = [None, None]

    def check(i):
        results[i] = gaitopt.verify(gaits[i])

    threads = [threading.Thread(target=check, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sys.stdout is stdout
    assert all(r is not None and r.passed for r in results)
    assert results[0].energy < results[1].energy and np.isfinite(results[1].energy)
