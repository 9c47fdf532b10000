"""The package as a user installs it (issue 27): `dir(dualctl)` is the
public API."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import dualctl


def _python(code: str) -> subprocess.CompletedProcess:
    """`code` in a fresh interpreter (nothing imported by other tests)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120
    )


def _ok(code: str) -> str:
    r = _python(code)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_dir_is_the_public_api():
    """No `Any`, `Optional`, `annotations` or other helper beside `__all__`."""
    out = _ok("""
        import dualctl
        print(" ".join(sorted(n for n in dir(dualctl) if not n.startswith("_"))))
        print(" ".join(sorted(dualctl.__all__)))
    """)
    public, all_ = (line.split() for line in out.splitlines())
    assert public == sorted(set(all_) - {"__version__"}), set(public) ^ set(all_)
    for name in dualctl.__all__:
        assert hasattr(dualctl, name), name
