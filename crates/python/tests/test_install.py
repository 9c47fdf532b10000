"""The package as a user installs it (issue 27): the core install is numpy
only and `import dualctl` imports nothing heavier; what needs an extra says
which one; `dir(dualctl)` is the public API; the installed package is the
abi3 wheel. (The README's quick-start runs in a fresh venv from the wheel in
scripts/test.sh.)"""

from __future__ import annotations

import importlib.metadata
import pathlib
import subprocess
import sys
import textwrap

import dualctl

CRATE = pathlib.Path(__file__).resolve().parents[1]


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


def test_import_dualctl_needs_numpy_only():
    """The core install is light: `import dualctl` and a run import no extra."""
    out = _ok("""
        import sys
        import dualctl
        dualctl.simulate("ntna", dualctl.Scenario.default().with_values({"trajectory.duration": 1.0}))
        heavy = ("pandas", "matplotlib", "mujoco", "ray", "tqdm")
        print(" ".join(m for m in heavy if m in sys.modules))
    """)
    assert out.strip() == ""
    meta = importlib.metadata.metadata("dualctl")
    requires = meta.get_all("Requires-Dist") or []
    core = [r for r in requires if "extra ==" not in r]
    assert [r.split(">")[0].split("=")[0].strip() for r in core] == ["numpy"], requires
    extras = set(meta.get_all("Provides-Extra") or [])
    assert {"pandas", "mujoco", "ray", "progress"} <= extras, extras


_BLOCKED = """
    import sys
    sys.modules[{module!r}] = None   # as if it were not installed
    import dualctl
    s = dualctl.Scenario.default().with_values({{"trajectory.duration": 1.0}})
    try:
        {call}
    except ImportError as e:
        print(type(e).__name__, e)
    else:
        print("no error")
"""


def test_to_pandas_without_pandas_names_the_extra():
    for call in ('dualctl.simulate("ntna", s).to_pandas()',
                 'dualctl.montecarlo(s, trials=2, threads=1).to_pandas()'):
        out = _ok(_BLOCKED.format(module="pandas", call=call))
        assert out.startswith("ImportError to_pandas() needs pandas"), out
        assert "pip install 'dualctl[pandas]'" in out, out


def test_mujoco_without_mujoco_names_the_extra():
    out = _ok(_BLOCKED.format(module="mujoco", call="import dualctl.mujoco"))
    assert out.startswith("ImportError dualctl.mujoco needs MuJoCo"), out
    assert "pip install 'dualctl[mujoco]'" in out, out


def test_the_installed_package_is_the_abi3_wheel():
    """One wheel for every CPython >= 3.9 (pyo3's abi3-py39 feature), so a
    Python user needs no Rust toolchain."""
    cargo = (CRATE / "Cargo.toml").read_text()
    assert 'features = ["abi3-py39"]' in cargo
    wheel = importlib.metadata.distribution("dualctl").read_text("WHEEL") or ""
    tags = [line.split(":", 1)[1].strip() for line in wheel.splitlines() if line.startswith("Tag:")]
    assert tags and all(t.startswith("cp39-abi3-") for t in tags), wheel
    assert dualctl.__version__ == importlib.metadata.version("dualctl")
