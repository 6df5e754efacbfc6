"""CLI user errors: one line naming the flag and the fix, exit status 2, no traceback (issue 16
part 3); ``--debug`` keeps the traceback; a missing extra names the install line, a broken
import is not hidden (issue 17 part 3)."""

import configparser
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from coohoi_envs import cli

ROOT = Path(__file__).resolve().parents[1]


def _coohoi(*args, pythonpath=(), cwd=None):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([*map(str, pythonpath), str(ROOT)]))
    return subprocess.run([sys.executable, "-m", "coohoi_envs.cli", *map(str, args)], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=300)


def _one_line_error(r):
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    (d / "used").mkdir()
    (d / "used" / "checkpoint.pt").write_bytes(b"")  # a run directory: only its checkpoint's existence matters
    return d


CASES = [
    (["train", "amp", "--out", "{d}/used"], ["--out", "--resume"]),
    (["evaluate", "{d}/missing"], ["RUN_OR_CHECKPOINT", "checkpoint.pt"]),
    (["train", "amp", "--out", "{d}/new", "--num-envs", "0"], ["--num-envs", "> 0"]),
    (["train", "mappo", "--out", "{d}/new", "--num-envs", "0"], ["--num-envs"]),
    (["train", "amp", "--out", "{d}/new", "--set", "lrr=1e-3"], ["--set lrr", "valid:", " lr,", "num_epochs"]),
    (["train", "amp", "--out", "{d}/new", "--set", "net.actor_hiden=64"], ["net.actor_hidden"]),
    (["train", "amp", "--out", "{d}/new", "--set", "lr=5"], ["--set lr"]),
    (["train", "amp", "--out", "{d}/new", "--env-set", "mas=1,2"], ["--env-set", "'mas'", "mass"]),
    (["train", "amp", "--out", "{d}/new", "--env-set", "mass=-1,2"], ["--env-set", "mass"]),
    (["train", "amp", "--out", "{d}/new", "--env", "Foo-v0"], ["--env Foo-v0", "CooHOI-Carry-v0"]),
    (["train", "amp", "--out", "{d}/new", "--num-envs", "6", "--workers", "4"], ["--num-envs=6", "--workers=4"]),
    (["train", "amp", "--out", "{d}/new", "--device", "gpu0"], ["--device"]),
    (["train", "mappo", "--out", "{d}/new", "--init", "{d}/missing"], ["--init"]),
    (["evaluate", "{d}/used", "--episodes", "0"], ["--episodes"]),
    (["evaluate", "{d}/used", "--seeds", "-1"], ["--seeds"]),
    (["train", "amp", "--out", "{d}/new", "--bogus"], ["unrecognized", "--bogus", "coohoi train amp --help"]),
    (["render", "frame", "--env", "Foo-v0", "--out", "{d}/f.png"], ["--env", "CooHOI-Carry-v0"]),
    (["demo", "--seconds", "0", "--out", "{d}/d.gif"], ["--seconds"]),
    (["plot", "{d}/missing"], ["RUN", "metrics.csv"]),
]


class _Result:
    def __init__(self, returncode: int, stderr: str) -> None:
        self.returncode, self.stderr = returncode, stderr


def _in_process(args, capsys):
    """``coohoi ARGS`` through ``cli.main`` (as the entry point calls it; argparse errors exit 2)."""
    try:
        rc = cli.main([str(a) for a in args])
    except SystemExit as e:
        rc = e.code
    return _Result(rc, capsys.readouterr().err)


# the real entry point for a few (subprocess: exit status and stderr as a user sees them), the
# same mechanism in-process for the rest (a subprocess pays the torch import each time)
SUBPROCESS = {0, 1, 2, 4}


@pytest.mark.parametrize("i", range(len(CASES)), ids=[" ".join(a[:2] + a[-2:]) for a, _ in CASES])
def test_user_error_is_one_line_naming_the_flag(dirs, i, capsys):
    args, needles = CASES[i]
    args = [a.format(d=dirs) for a in args]
    r = _coohoi(*args) if i in SUBPROCESS else _in_process(args, capsys)
    line = _one_line_error(r)
    assert line.startswith("coohoi "), line
    for n in needles:
        assert n in line, (n, line)
    assert not (dirs / "new").exists(), "a rejected command must not start a run"


def test_flags_are_named_not_config_fields(dirs):
    line = _one_line_error(_coohoi("train", "amp", "--out", dirs / "new", "--num-envs", "0"))
    assert "num_worlds" not in line and "num_envs" not in line


def test_debug_keeps_the_traceback(dirs):
    r = _coohoi("train", "amp", "--out", dirs / "new", "--set", "lrr=1", "--debug")
    assert r.returncode not in (0, 2) and "Traceback" in r.stderr and "UsageError" in r.stderr


BLOCKER = """
    import sys
    class _Missing:  # behaves as if the baselines extra were not installed
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("torch", "torchrl", "tensordict"):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, _Missing())
"""


@pytest.mark.parametrize("args", [["train", "amp", "--out", "x", "--num-envs", "4"], ["evaluate", "x"],
                                  ["reproduce", "--out", "x"]])
def test_missing_extra_names_the_install_line(tmp_path, args):
    (tmp_path / "sitecustomize.py").write_text(textwrap.dedent(BLOCKER))
    line = _one_line_error(_coohoi(*args, pythonpath=[tmp_path], cwd=tmp_path))
    assert "baselines" in line and 'pip install -e ".[baselines]"' in line and "'torch'" in line


def test_env_commands_work_without_the_extra(tmp_path):
    (tmp_path / "sitecustomize.py").write_text(textwrap.dedent(BLOCKER))
    r = _coohoi("--help", pythonpath=[tmp_path], cwd=tmp_path)
    assert r.returncode == 0 and "demo" in r.stdout and "render" in r.stdout


def test_broken_import_of_an_installed_module_is_not_hidden(tmp_path, monkeypatch):
    (tmp_path / "broken_cmd.py").write_text("from torchrl import no_such_name\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ImportError, match="no_such_name"):
        cli.build_parser({"broken": "broken_cmd:add_parser"})
    (tmp_path / "broken_sub.py").write_text("import torchrl.no_such_submodule\n")  # torchrl is installed
    with pytest.raises(ModuleNotFoundError, match="no_such_submodule"):
        cli.build_parser({"broken": "broken_sub:add_parser"})
    with pytest.raises(ModuleNotFoundError, match="no_such_module"):  # our own module missing: a bug
        cli.build_parser({"ghost": "coohoi_envs.no_such_module:add_parser"})


def test_extra_modules_match_setup_cfg():
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    reqs = [r.strip() for r in cfg["options.extras_require"]["baselines"].strip().splitlines() if r.strip()]
    names = {r.split(">")[0].split("=")[0].split("<")[0].strip() for r in reqs}
    assert names == {m for m, e in cli.EXTRA_MODULES.items() if e == "baselines"}
